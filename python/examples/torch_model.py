"""A safety classifier fine-tuned in PyTorch, certified and planned with in slgp.

Rebuilds the bundled classifier in torch (slgp.torch_models) and checks that
it gives our outputs; fine-tunes it on simulator labels of random-policy
transitions; loads it back, which makes the models uncalibrated; saves them
as a run folder, certifies τ for the new weights with slgp.calibrate, and runs
the same episodes with the bundled and the tuned classifier.

    PYTHONPATH=build/python python3 python/examples/torch_model.py [--out DIR]   (needs python3-torch)
"""

import argparse
import pathlib
import tempfile

import numpy as np
import torch

import slgp
import slgp.torch_models as tm


def random_transitions(models, steps=20_000, seed=0):
    """States, latent actions (encoded as the classifier was trained) and safety labels of random actions."""
    env = slgp.Env(models.maze, seed=seed)
    rng = np.random.default_rng(seed)
    states, nexts, safe = [], [], []
    while sum(len(s) for s in states) < steps:
        obs, _ = env.reset()
        out = env.step_many(rng.uniform(-1, 1, size=(400, 2)).astype(np.float32))
        path = np.vstack([obs[None, :], out["obs"]])
        states.append(path[:-1]), nexts.append(path[1:]), safe.append(~out["unsafe"])
    s, s2 = np.vstack(states), np.vstack(nexts)
    return s, models.world_model.encode(s, s2), np.concatenate(safe).astype(np.float32)


def episodes(models, tau, count=6):
    planner = slgp.Planner("slgp", models, seed=0)
    planner.params["tau"] = tau
    results = [planner.episode(seed=2, index=i) for i in range(count)]
    return sum(r["success"] for r in results), np.mean([r["wall_contact"] for r in results])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", help="run folder for the tuned models (default: a temporary folder)")
    parser.add_argument("--calibration-steps", type=int, default=10_000,
                        help="executed planner steps of the calibration (the program's default is 40,000)")
    args = parser.parse_args()

    models = slgp.Models.bundled()
    module = tm.from_slgp(models.classifier)
    s, z, y = random_transitions(models)
    with torch.no_grad():
        gap = np.abs(module(torch.from_numpy(s), torch.from_numpy(z)).numpy() - models.classifier(s, z)).max()
    print(f"torch vs slgp on {len(s)} transitions: max |Δc| = {gap:.2e}; {100 * (1 - y.mean()):.1f}% unsafe")

    module.train()
    optimiser = torch.optim.Adam(module.parameters(), lr=3e-4)
    weight = torch.where(torch.from_numpy(y) > 0.5, 0.5 / y.mean(), 0.5 / (1 - y.mean()))  # balanced classes
    for _ in range(50):
        optimiser.zero_grad()
        p = module(torch.from_numpy(s), torch.from_numpy(z))
        loss = torch.nn.functional.binary_cross_entropy(p, torch.from_numpy(y), weight=weight)
        loss.backward()
        optimiser.step()
    module.eval()
    print(f"fine-tuned 50 Adam steps in torch: weighted BCE {loss.item():.4f}")

    tuned = slgp.Models.bundled()
    tm.to_slgp(module, tuned.classifier)
    print("tuned models:", tuned.threshold_source)

    run = pathlib.Path(args.out or tempfile.mkdtemp(prefix="slgp-torch-"))
    tuned.save(run)
    slgp.collect(out=run / "dataset.bin", transitions=50_000, seed=0)
    report = slgp.calibrate(run / "calib", run=run, samples=args.calibration_steps, threads=0)
    certified = slgp.Models.load(run)
    print(f"certified for the tuned weights: τ* = {certified.threshold:g} ({certified.threshold_source})")
    del report

    for name, m, tau in (("bundled", models, models.threshold), ("torch-tuned", certified, certified.threshold)):
        success, contact = episodes(m, tau)
        print(f"{name:12s} τ = {tau:g}: success {success}/6, mean wall contact {contact:.3f}")


if __name__ == "__main__":
    main()
