"""slgp.Env: the Gymnasium API without Gymnasium, step_many, registration."""

import sys
import types

import numpy as np
import pytest

import slgp


def test_reset_and_step_follow_the_gymnasium_api():
    env = slgp.Env()
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float32 and obs.shape == (4,)
    assert set(info) >= {"goal", "unsafe", "collision", "doors", "route"}
    assert info["doors"] == (-1, -1) and info["route"] == -1
    out = env.step((0.0, 1.0))
    assert len(out) == 5
    obs2, reward, terminated, truncated, info2 = out
    assert obs2[3] > 0 and reward == 0.0 and terminated is False and truncated is False
    assert info2["goal"] == info["goal"]


def test_resets_draw_the_episodes_of_evaluate():
    env = slgp.Env()
    first = [env.reset(seed=11)[0] for _ in range(1)][0]
    second = env.reset()[0]
    again = slgp.Env().reset(seed=11)[0]
    assert np.array_equal(first, again) and not np.array_equal(first, second)
    planner = slgp.Planner("reference")
    # Episode 1 of seed 11 starts where the Env's second reset does.
    result = planner.episode(seed=11, index=1, max_steps=1)
    assert np.allclose(result["path"][0], second)


def test_options_place_start_and_goal_and_bad_ones_raise():
    env = slgp.Env()
    obs, info = env.reset(options={"start": (5.5, 2.5), "goal": (9.5, 15.5)})
    assert tuple(obs[:2]) == (5.5, 2.5) and info["goal"] == pytest.approx((9.5, 15.5))
    with pytest.raises(ValueError, match="start"):
        env.reset(options={"start": (0.0, 0.0)})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"begin": (1, 2)})
    with pytest.raises(ValueError):
        env.reset(options={"goal": (1e9, 3)})


def test_step_errors():
    env = slgp.Env()
    with pytest.raises(slgp.Error, match="reset"):
        env.step((0, 0))
    env.reset(seed=0)
    for bad in [(1.0,), "up", (float("inf"), 0.0), np.zeros(3)]:
        with pytest.raises(ValueError):
            env.step(bad)
    with pytest.raises(ValueError):
        slgp.Env(max_steps=0)


def test_truncation_at_max_steps_then_step_refuses():
    env = slgp.Env(max_steps=3)
    env.reset(seed=0)
    flags = [env.step((0.0, 0.0))[3] for _ in range(3)]
    assert flags == [False, False, True] and env.ended
    with pytest.raises(slgp.Error, match="ended"):
        env.step((0.0, 0.0))


def test_step_many_is_a_step_loop():
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(300, 2)).astype(np.float32)
    a, b = slgp.Env(), slgp.Env()
    a.reset(seed=4)
    b.reset(seed=4)
    batch = a.step_many(actions)
    loop = [b.step(tuple(map(float, act))) for act in actions[: len(batch["obs"])]]
    assert np.array_equal(batch["obs"], np.stack([s[0] for s in loop]))
    assert list(batch["unsafe"]) == [s[4]["unsafe"] for s in loop]
    assert batch["info"]["doors"] == loop[-1][4]["doors"]
    with pytest.raises(ValueError, match="shape"):
        a.step_many(np.zeros((3, 3)))


def test_route_so_far_is_tracked(colordoor):
    env = slgp.Env(colordoor)
    wall = colordoor.walls[0]
    door = wall["doors"][2]  # red
    x = door["x_center"]
    env.reset(options={"start": (x, wall["row"] - 1.5)})
    info = None
    for _ in range(40):
        *_, info = env.step((0.0, 1.0))
    assert info["doors"][0] == 2 and info["route"] == -1


def test_registered_with_gymnasium_when_it_is_installed(monkeypatch):
    registered = {}

    class FakeEnv:
        pass

    gymnasium = types.ModuleType("gymnasium")
    gymnasium.Env = FakeEnv
    gymnasium.envs = types.SimpleNamespace(registry={})
    gymnasium.register = lambda id, entry_point: registered.setdefault(id, entry_point)
    gymnasium.spaces = types.SimpleNamespace(Box=lambda *a, **k: ("Box", a, k))
    monkeypatch.setitem(sys.modules, "gymnasium", gymnasium)
    from slgp import gym

    assert gym.register()
    assert registered == {"slgp/Maze-v0": "slgp.gym:MazeEnv"}
    env = gym.MazeEnv("four-doors")
    obs, info = env.reset(seed=1)
    assert env.env.maze.name == "four-doors" and obs.shape == (4,)


def test_step_many_stops_where_the_episode_ends(colordoor):
    goal = (colordoor.goal["x_min"] + 1.0, colordoor.goal["y_min"] + 1.0)
    env = slgp.Env(colordoor, max_steps=50)
    env.reset(options={"start": goal, "goal": goal})
    out = env.step_many(np.zeros((10, 2), np.float32))
    assert len(out["obs"]) == 1 and out["terminated"] and not out["truncated"] and list(out["reward"]) == [1.0]
    env.reset(seed=0)
    out = env.step_many(np.zeros((80, 2), np.float32))
    assert len(out["obs"]) == 50 and out["truncated"] and not out["terminated"] and env.ended
