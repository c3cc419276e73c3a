"""slgp.Models: the networks on numpy batches, state_dict and load_state_dict."""

import numpy as np
import pytest

import slgp


def batch(n=16, seed=0):
    rng = np.random.default_rng(seed)
    states = np.column_stack([rng.uniform(2.5, 16.5, n), rng.uniform(1.5, 16.5, n), rng.uniform(-1, 1, n),
                              rng.uniform(-1, 1, n)]).astype(np.float32)
    latents = rng.normal(size=(n, 2)).astype(np.float32)
    return states, latents


def test_bundled_models_describe_themselves(models):
    assert models.calibrated and models.maze.name == "colordoor"
    assert "bundled" in models.label and 0 < models.threshold < 1
    assert models.world_model.latent == 2 and models.world_model.features == "absolute"


def test_networks_on_batches(models):
    states, latents = batch()
    nxt = models.world_model.predict(states, latents)
    assert nxt.shape == (16, 4) and nxt.dtype == np.float32
    assert np.abs(nxt[:, :2] - states[:, :2]).max() < 1.0, "one step moves less than a cell"
    p = models.classifier(states, latents)
    assert p.shape == (16,) and ((p >= 0) & (p <= 1)).all()
    a = models.decoder(states, latents)
    assert a.shape == (16, 2) and np.abs(a).max() <= 1.0
    one = models.world_model.predict(states[0], latents[0])
    assert one.shape == (4,) and np.allclose(one, nxt[0])
    z = models.world_model.encode(states, nxt)
    assert z.shape == (16, 2)


def test_results_own_their_buffers_without_a_copy(models):
    states, latents = batch()
    nxt = models.world_model.predict(states, latents)
    assert not nxt.flags.owndata and nxt.base is not None  # a view of the C++ matrix
    nxt[0, 0] = 1.0  # writable, and ours alone
    assert models.world_model.predict(states, latents)[0, 0] != 1.0


def test_bad_batches_raise_value_error(models):
    states, latents = batch()
    with pytest.raises(ValueError, match=r"\(n, 4\)"):
        models.world_model.predict(states[:, :3], latents)
    with pytest.raises(ValueError, match="as many rows"):
        models.classifier(states, latents[:5])
    bad = states.copy()
    bad[2, 1] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        models.decoder(bad, latents)
    with pytest.raises(ValueError):
        models.world_model.predict("states", latents)


def test_state_dict_names_are_torch_names(models):
    sd = models.world_model.state_dict()
    assert {"encoder.0.weight", "encoder.1.weight", "encoder.1.bias", "decoder.6.weight", "state_norm.mean",
            "delta_norm.std"} <= set(sd)
    assert sd["decoder.0.weight"].shape == (128, 6) and sd["decoder.1.weight"].shape == (128,)
    assert set(models.classifier.state_dict()) >= {"net.0.weight", "net.6.bias", "state_norm.std"}


def test_load_state_dict_round_trip_and_errors():
    models = slgp.Models.bundled()  # its own: loading weights changes it
    states, latents = batch()
    before = models.classifier(states, latents)
    sd = models.classifier.state_dict()
    models.classifier.load_state_dict(sd)
    assert np.array_equal(models.classifier(states, latents), before)
    assert not models.calibrated and "load_state_dict" in models.threshold_source
    changed = dict(sd)
    changed["net.6.bias"] = sd["net.6.bias"] + 1.0
    models.classifier.load_state_dict(changed)
    after = models.classifier(states, latents)
    assert (after >= before).all() and (after > before).any()  # a higher logit; some p are 1 in float
    with pytest.raises(ValueError, match="missing"):
        models.classifier.load_state_dict({k: v for k, v in sd.items() if k != "net.0.weight"})
    with pytest.raises(ValueError, match="shape"):
        models.classifier.load_state_dict({**sd, "net.0.weight": np.zeros((3, 3), np.float32)})
    with pytest.raises(ValueError, match="unexpected"):
        models.classifier.load_state_dict({**sd, "net.9.weight": sd["net.0.weight"]})


def test_models_load_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        slgp.Models.load(tmp_path / "no-run")
    with pytest.raises(ValueError, match="calibration"):
        slgp.Models.load("assets/models", calibration="maybe")
    with pytest.raises(ValueError, match="models"):
        slgp.Models.bundled(models="mine")


def test_run_folder_models_load(models):
    run = slgp.Models.load("assets/models")  # the bundled folder has the run-folder layout
    states, latents = batch()
    assert np.array_equal(run.classifier(states, latents), models.classifier(states, latents))
    assert run.run_dir == "assets/models"


def test_a_map_without_models_gets_the_general_ones():
    maze = slgp.maps_generate(seed=303, count=1)[0]
    general = slgp.Models.bundled(maze)
    assert general.map_general and general.maze.name == maze.name
    assert "general" in general.label and general.world_model.features == "egocentric"
    states = np.array([[maze.start["x_min"] + 0.5, maze.start["y_min"] + 0.5, 0, 0]], np.float32)
    assert general.world_model.state_input(states).shape == (1, general.world_model.input_dim)
    with pytest.raises(slgp.Error, match="prepare"):
        slgp.Models.bundled(maze, models="map")
    with pytest.raises(slgp.Error, match="absolute"):
        slgp.Models.bundled().bind(maze)
