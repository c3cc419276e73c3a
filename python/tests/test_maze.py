"""slgp.Maze and slgp.maps_generate."""

import numpy as np
import pytest

import slgp


def test_bundled_colordoor_has_its_layout(colordoor):
    assert colordoor.name == "colordoor"
    assert colordoor.route_count == 9
    assert [w["name"] for w in colordoor.walls] == ["A", "B"]
    assert [d["color"] for d in colordoor.walls[0]["doors"]] == ["green", "blue", "red"]
    assert colordoor.routes[6]["colors"] == ["red", "green"]
    grid = colordoor.grid
    assert grid.shape == (colordoor.height, colordoor.width) and grid.dtype == np.uint8
    assert grid[0].all() and grid[:, 0].all(), "the border is wall"
    row = colordoor.walls[0]["row"]
    door = colordoor.walls[0]["doors"][0]
    assert grid[row, door["first_column"]] == 0
    assert colordoor.door_colors[row, door["first_column"]] == colordoor.palette.index("green")


def test_every_bundled_map_loads():
    for name in ("colordoor", "three-walls", "four-doors"):
        maze = slgp.Maze.bundled(name)
        assert maze.name == name and maze.route_count == np.prod([len(w["doors"]) for w in maze.walls])


def test_unknown_bundled_map_names_the_known_ones():
    with pytest.raises(ValueError, match="four-doors"):
        slgp.Maze.bundled("five-doors")


def test_load_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        slgp.Maze.load(tmp_path / "missing.map")
    bad = tmp_path / "bad.map"
    bad.write_text("slgp-map 1\nname bad\n")
    with pytest.raises(slgp.Error, match="bad.map"):
        slgp.Maze.load(bad)
    with pytest.raises(slgp.Error):
        slgp.Maze.parse("not a map")


def test_parse_round_trips_the_text(colordoor):
    again = slgp.Maze.parse(colordoor.text, "copy")
    assert again.hash == colordoor.hash and again.routes == colordoor.routes


def test_step_matches_the_physics(colordoor):
    start = (12.5, 2.0, 0.0, 0.0)
    nxt, collision, safe = colordoor.step(start, (1.0, 0.0))
    gain, dt = colordoor.physics["action_gain"], colordoor.physics["dt"]
    assert nxt.dtype == np.float32 and not collision
    assert nxt[2] == pytest.approx(gain) and nxt[0] == pytest.approx(12.5 + gain * dt)
    with pytest.raises(ValueError, match="state"):
        colordoor.step((0.0, 0.0, 0.0, 0.0), (0.0, 0.0))  # inside the border wall
    with pytest.raises(ValueError):
        colordoor.step((12.5, 2.0, 0.0, 0.0), (float("nan"), 0.0))


def test_maps_generate_is_reproducible_and_checks_its_config():
    a = slgp.maps_generate(seed=5, count=3)
    b = slgp.maps_generate(seed=5, count=3)
    assert [m.text for m in a] == [m.text for m in b]
    assert [m.name for m in a] == ["gen-5-0", "gen-5-1", "gen-5-2"]
    assert slgp.maps_generate(seed=5, count=1)[0].text == a[0].text
    with pytest.raises(ValueError):
        slgp.maps_generate(seed=1, count=1, min_walls=3, max_walls=2)
    with pytest.raises(ValueError):
        slgp.maps_generate(count=0)
