"""Bad input at every entry point raises ValueError, FileNotFoundError,
KeyError or slgp.Error with a message — never a crash of the interpreter —
and a refused call leaves the object as it was."""

import shutil

import numpy as np
import pytest

import slgp
from conftest import ROOT

NAN = float("nan")


def test_maze_entry_points(tmp_path, colordoor):
    cases = [
        (lambda: slgp.Maze.load(tmp_path), slgp.Error),  # a folder, not a map
        (lambda: slgp.Maze.bundled("../etc/passwd"), ValueError),
        (lambda: slgp.Maze.parse(b"\xff\x00".decode("latin-1")), slgp.Error),
        (lambda: colordoor.route_colors(99), ValueError),
        (lambda: colordoor.step((12.5, 2.5, 0, 0), None), ValueError),
        (lambda: colordoor.step(None, (0, 0)), ValueError),
        (lambda: slgp.maps_generate(count=3, min_size=5), ValueError),
    ]
    for call, error in cases:
        with pytest.raises(error):
            call()


def test_env_entry_points():
    with pytest.raises(ValueError):
        slgp.Env(maze=42)
    with pytest.raises(FileNotFoundError):
        slgp.Env(maze="maps/nowhere.map")
    env = slgp.Env(max_steps=10_000)
    with pytest.raises(ValueError):
        env.reset(options=[("start", (1, 2))])
    with pytest.raises(ValueError):
        env.reset(options={"start": (12.5, 2.5, 5.0, 0.0)})  # above the top speed
    env.reset(seed=1)
    state = env.state
    with pytest.raises(ValueError, match="nothing was stepped"):
        env.step_many(np.array([[0.0, 0.0], [NAN, 0.0]], np.float32))
    assert env.state == state and env.steps == 0
    actions = np.zeros((3000, 2), np.float32)
    actions[2500, 1] = np.inf  # past the first blocks, which are stepped before it is seen
    with pytest.raises(ValueError, match="action 2500"):
        env.step_many(actions)
    assert env.state == state and env.steps == 0 and not env.ended


def test_models_entry_points(models, tmp_path):
    shutil.copytree(ROOT / "assets/models/wm", tmp_path / "wm")
    shutil.copytree(ROOT / "assets/models/clf", tmp_path / "clf")
    (tmp_path / "wm" / "world_model.ckpt").write_bytes(b"not a checkpoint")
    with pytest.raises(slgp.Error, match="world_model.ckpt"):
        slgp.Models.load(tmp_path, calibration="uncalibrated")
    with pytest.raises(ValueError):
        slgp.Models.bundled(map=3.5)
    with pytest.raises(ValueError):
        models.world_model.encode(np.zeros((2, 4)), np.zeros((3, 4)))
    with pytest.raises(ValueError):
        models.world_model.state_input(np.zeros((2, 5)))
    with pytest.raises(ValueError, match="not finite"):
        sd = models.decoder.state_dict()
        sd["net.0.bias"] = np.full_like(sd["net.0.bias"], np.inf)
        models.decoder.load_state_dict(sd)
    with pytest.raises(ValueError):
        models.decoder.load_state_dict({**models.decoder.state_dict(), "net.0.weight": "weights"})
    with pytest.raises(slgp.Error):
        models.save(tmp_path / "wm" / "world_model.ckpt")  # a file where the folder should go


def test_planner_entry_points(models):
    p = slgp.Planner("slgp", models)
    with pytest.raises(ValueError):
        p.begin((12.5, 2.5, NAN, 0))
    with pytest.raises(ValueError):
        p.episode(index=-1)
    with pytest.raises(ValueError):
        p.episode(start=(0, 0))
    with pytest.raises(ValueError):
        p.episode(max_steps=0)
    with pytest.raises(ValueError, match="position"):
        p.set_instruction("avoid the red door", position=(-1.0, 3.0))
    with pytest.raises(ValueError, match="unknown parameter"):
        p.params.update({"samples": 50, "sampels": 3})
    with pytest.raises(KeyError):
        p.params.help("nope")


def test_a_refused_parameter_change_leaves_every_parameter(models):
    p = slgp.Planner("rce", models)
    before = p.params.to_dict()
    with pytest.raises(ValueError, match="memory"):
        p.params.update({"samples": 100000, "horizon": 500, "dropout_masks": 64})
    with pytest.raises(ValueError, match="elites"):
        p.params.update({"alpha": 0.123456789, "elites": 1000})
    assert p.params.to_dict() == before
    p.params.update({"samples": 10, "elites": 5})  # checked together, in any order
    assert (p.params["samples"], p.params["elites"]) == (10, 5)


def test_command_entry_points(tmp_path):
    # What CLI11 refuses (an unknown flag, a value of the wrong type) is a ValueError;
    # what the command refuses is slgp.Error with the program's message.
    with pytest.raises(slgp.Error, match="at least 1"):
        slgp.evaluate(episodes=-3)
    with pytest.raises(ValueError, match="whole decimal number"):
        slgp.evaluate(episodes=float("inf"))
    with pytest.raises(slgp.Error):
        slgp.calibrate(tmp_path / "calib", data=tmp_path / "missing.bin")
    with pytest.raises(slgp.Error):
        slgp.data_info(tmp_path / "missing.bin")
    with pytest.raises(ValueError):
        slgp.command("evaluate", set=42)
