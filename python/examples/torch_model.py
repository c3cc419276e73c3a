"""A safety classifier trained in PyTorch, planned with in slgp.

Rebuilds the bundled classifier in torch (slgp.torch_models), checks that it
gives our outputs, fine-tunes it on simulator labels of transitions the
planner executes, loads it back and runs the same episodes with both.

    PYTHONPATH=build/python python3 python/examples/torch_model.py   (needs python3-torch)
"""

import numpy as np
import torch

import slgp
import slgp.torch_models as tm


def planner_transitions(models, episodes=4):
    """States, latent actions and safety labels of the transitions slgp executes."""
    planner = slgp.Planner("slgp", models, seed=0)
    states, nexts, safe = [], [], []
    for index in range(episodes):
        result = planner.episode(seed=1, index=index)
        path = result["path"]
        for s, s2 in zip(path[:-1], path[1:]):
            states.append(s), nexts.append(s2)
            safe.append(float(not models.maze.wall_adjacent[int(s2[1]), int(s2[0])]))
    s, s2 = np.array(states, np.float32), np.array(nexts, np.float32)
    return s, models.world_model.encode(s, s2), np.array(safe, np.float32)


def main():
    models = slgp.Models.bundled()
    module = tm.from_slgp(models.classifier)
    s, z, y = planner_transitions(models)
    with torch.no_grad():
        gap = np.abs(module(torch.from_numpy(s), torch.from_numpy(z)).numpy() - models.classifier(s, z)).max()
    print(f"torch vs slgp on {len(s)} planner transitions: max |Δc| = {gap:.2e}")

    module.train()
    optimiser = torch.optim.Adam(module.parameters(), lr=1e-4)
    for epoch in range(20):
        optimiser.zero_grad()
        loss = torch.nn.functional.binary_cross_entropy(module(torch.from_numpy(s), torch.from_numpy(z)),
                                                        torch.from_numpy(y))
        loss.backward()
        optimiser.step()
    print(f"fine-tuned 20 steps, BCE {loss.item():.4f}")
    module.eval()

    tuned = slgp.Models.bundled()
    tm.to_slgp(module, tuned.classifier)
    print("tuned models:", tuned.threshold_source)
    for name, m in (("bundled", models), ("torch-tuned", tuned)):
        planner = slgp.Planner("slgp", m, seed=0)
        planner.params["tau"] = models.threshold  # the same τ for both (the tuned one is uncalibrated)
        results = [planner.episode(seed=2, index=i) for i in range(3)]
        print(f"{name:12s} success {sum(r['success'] for r in results)}/3, "
              f"wall contact {np.mean([r['wall_contact'] for r in results]):.3f}")


if __name__ == "__main__":
    main()
