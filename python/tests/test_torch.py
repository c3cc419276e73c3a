"""PyTorch both ways (skipped without python3-torch): our networks rebuilt in
torch reproduce our outputs, and a classifier trained in torch plans in slgp."""

import numpy as np
import pytest

import slgp

torch = pytest.importorskip("torch")
tm = pytest.importorskip("slgp.torch_models")

from test_models import batch  # noqa: E402


@pytest.mark.parametrize("which", ["world_model", "classifier", "decoder"])
def test_torch_modules_reproduce_our_outputs(models, which):
    network = getattr(models, which)
    module = tm.from_slgp(network)
    states, latents = batch(64, seed=3)
    ours = network(states, latents)
    with torch.no_grad():
        theirs = module(torch.from_numpy(states), torch.from_numpy(latents)).numpy()
    assert theirs.shape == ours.shape
    assert np.abs(theirs - ours).max() < 1e-5


def test_torch_encoder_reproduces_ours(models):
    module = tm.from_slgp(models.world_model)
    states, latents = batch(32, seed=4)
    nxt = models.world_model.predict(states, latents)
    with torch.no_grad():
        z = module.encode(torch.from_numpy(states), torch.from_numpy(nxt)).numpy()
    assert np.abs(z - models.world_model.encode(states, nxt)).max() < 1e-5


def test_general_models_take_slgps_features():
    maze = slgp.maps_generate(seed=303, count=1)[0]
    general = slgp.Models.bundled(maze)
    module = tm.from_slgp(general.classifier)
    states = np.array([[maze.start["x_min"] + 0.5 + 0.1 * i, maze.start["y_min"] + 0.5, 0, 0] for i in range(8)],
                      np.float32)
    latents = np.zeros((8, 2), np.float32)
    with pytest.raises(ValueError, match="state_input"):
        module(torch.from_numpy(states), torch.from_numpy(latents))
    x = torch.from_numpy(general.classifier.state_input(states))
    with torch.no_grad():
        theirs = module(torch.from_numpy(states), torch.from_numpy(latents), state_input=x).numpy()
    assert np.abs(theirs - general.classifier(states, latents)).max() < 1e-5


def test_a_classifier_trained_in_torch_plans_in_slgp():
    models = slgp.Models.bundled()
    torch.manual_seed(0)
    module = tm.from_slgp(models.classifier).train()
    # A few steps of fine-tuning on simulator labels of random transitions.
    maze = models.maze
    rng = np.random.default_rng(0)
    states, actions, labels = [], [], []
    env = slgp.Env(maze)
    obs, _ = env.reset(seed=0)
    for _ in range(400):
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        nxt, _, safe = maze.step(obs, action)
        states.append(obs), actions.append(nxt), labels.append(float(safe))
        obs = nxt if not env.maze.position_problem(float(nxt[0]), float(nxt[1])) else env.reset()[0]
    s = np.array(states, np.float32)
    z = models.world_model.encode(s, np.array(actions, np.float32))
    y = torch.tensor(labels)
    optimiser = torch.optim.Adam(module.parameters(), lr=1e-4)
    for _ in range(5):
        optimiser.zero_grad()
        loss = torch.nn.functional.binary_cross_entropy(module(torch.from_numpy(s), torch.from_numpy(z)), y)
        loss.backward()
        optimiser.step()
    module.eval()
    tm.to_slgp(module, models.classifier)
    with torch.no_grad():
        theirs = module(torch.from_numpy(s), torch.from_numpy(z)).numpy()
    assert np.abs(models.classifier(s, z) - theirs).max() < 1e-5
    assert not models.calibrated
    planner = slgp.Planner("slgp", models, seed=0)
    planner.params.update({"samples": 64, "horizon": 10, "iterations": 2})
    action = planner.act((12.5, 2.5, 0, 0))
    assert np.isfinite(action).all()
