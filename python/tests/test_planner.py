"""slgp.Planner: parameters, act, begin/iterate reports, instructions, episodes."""

import numpy as np
import pytest

import slgp
from conftest import small

START = (12.5, 2.5, 0.0, 0.0)


def test_methods_are_the_registry():
    names = slgp.methods()
    assert {"slgp", "slgp_lang", "cem", "rce", "reference", "mpc_oracle", "random"} <= set(names)
    with pytest.raises(ValueError, match="slgp_lang"):
        slgp.Planner("slgp_langg")


def test_params_are_a_checked_mapping(models):
    p = slgp.Planner("slgp", models)
    assert p.params["samples"] == 200 and isinstance(p.params["samples"], int)
    assert isinstance(p.params["route_cost"], bool) and p.params["elite_mode"] in ("soft", "hard", "hybrid")
    p.params["samples"] = 300
    p.params["alpha"] = 0.5
    assert p.params["samples"] == 300 and p.params["alpha"] == pytest.approx(0.5)
    assert "horizon" in p.params and len(p.params) == len(list(p.params))
    with pytest.raises(ValueError, match="samples"):
        p.params["samples"] = -5
    with pytest.raises(ValueError):
        p.params["elites"] = 100000  # more elites than samples
    with pytest.raises(ValueError):
        p.params["alpha"] = "lots"
    with pytest.raises(KeyError, match="known"):
        p.params["sample"]
    with pytest.raises(ValueError):
        p.params["horizon"] = [1, 2]


def test_act_plans_and_is_reproducible(models):
    a = small(slgp.Planner("slgp", models, seed=1)).act(START)
    b = small(slgp.Planner("slgp", models, seed=1)).act(START)
    c = small(slgp.Planner("slgp", models, seed=2)).act(START)
    assert a.shape == (2,) and a.dtype == np.float32 and np.abs(a).max() <= 1
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_act_checks_its_inputs(models):
    p = small(slgp.Planner("slgp", models))
    with pytest.raises(ValueError, match="obs"):
        p.act((0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="top speed"):
        p.act((12.5, 2.5, 9.0, 0.0))
    with pytest.raises(ValueError, match="goal"):
        p.act(START, goal=(-3.0, 1.0))
    with pytest.raises(ValueError):
        p.act((1.0, 2.0, 3.0))


def test_iteration_reports_are_views_of_their_snapshot(models):
    p = small(slgp.Planner("slgp", models), samples=50, horizon=12, iterations=3)
    with pytest.raises(slgp.Error, match="begin"):
        p.iterate()
    p.begin(START)
    r1 = p.iterate()
    r2 = p.iterate()
    assert r1.samples.shape == (50, 12, 2) and r1.states.shape == (50, 13, 4)
    assert np.allclose(r1.states[:, 0, :], START) and np.array_equal(r1.states[:, 1:, :2], r1.samples)
    assert not r1.samples.flags.owndata and not r1.samples.flags.writeable
    assert r1.elites.shape == (8, 12, 2) and r1.elite_mean.shape == (12, 2)
    assert np.allclose(r1.elite_mean, r1.samples[r1.elite_indices].mean(axis=0), atol=1e-5)
    assert r1.best.shape == (12, 2) and r1.costs.shape == (50,) and r1.mean.shape == (12, 2)
    assert 0 <= r1.safe_mass <= 1 and 0 <= r1.feasible <= 50 and r1.iteration == 1 and r2.iteration == 2
    assert not np.array_equal(r1.samples, r2.samples), "each report keeps its own iteration"
    assert r2.best_cost <= r1.best_cost


def test_instructions(models):
    p = small(slgp.Planner("slgp_lang", models))
    m = p.set_instruction("go through the red door then the green door")
    assert m.accepted and m.routes == [6] and p.instruction
    assert len(m.lateral_targets) == 2
    rejected = p.set_instruction("go through the purple door")
    assert not rejected and rejected.reason and rejected.routes == []
    assert p.set_instruction(None) is None and p.instruction is None
    constrained = p.set_instruction("avoid the red door")
    assert constrained.constrained and 6 not in constrained.routes and len(constrained.routes) == 4


def test_an_instructed_episode_takes_its_route(models):
    p = slgp.Planner("slgp_lang", models, seed=0)
    assert p.set_instruction("go through the blue door and then the red door").routes == [5]
    result = p.episode(seed=0, index=0)
    assert result["success"] and result["route"] == 5 and result["instructed_route"] == 5
    assert result["path"].shape == (result["steps"] + 1, 4) and result["wall_contact"] == 0


def test_simulator_planners_need_no_models():
    maze = slgp.maps_generate(seed=9, count=1)[0]
    p = slgp.Planner("reference", map=maze)
    assert p.models is None and p.maze.name == maze.name
    with pytest.raises(ValueError, match="not both"):
        slgp.Planner("slgp", slgp.Models.bundled(), map=maze)
    with pytest.raises(ValueError):
        slgp.Planner("slgp", models="assets/models")


def test_general_models_plan_on_a_generated_map():
    maze = slgp.maps_generate(seed=303, count=1)[0]
    p = small(slgp.Planner("slgp", map=maze, seed=0))
    assert p.models.map_general and p.maze.name == maze.name
    start = (maze.start["x_min"] + maze.start["x_max"]) / 2, (maze.start["y_min"] + maze.start["y_max"]) / 2
    action = p.act(start)
    assert np.isfinite(action).all() and np.abs(action).max() <= 1
    p.begin(start)
    assert p.iterate().samples.shape == (64, 10, 2)
