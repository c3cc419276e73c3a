"""slgp.match against `slgp match --json`."""

import json

import pytest

import slgp
from conftest import run_program


@pytest.mark.parametrize("text", [
    "go through the red door then the green door",
    "avoid the red door",
    "go through the purple door",
    "take the blue door twice",
])
def test_match_is_the_programs_match(slgp_program, text):
    ours = slgp.match(text).to_dict()
    theirs = json.loads(run_program(slgp_program, "match", text, "--json"))
    for key in ("accepted", "routes", "reason", "constraints", "route_set", "chosen_route"):
        assert ours.get(key) == theirs.get(key), key


def test_match_on_other_maps_and_places():
    four = slgp.Maze.bundled("four-doors")
    m = slgp.match("the door nearest to me", maze=four, position=(3.5, 2.5))
    assert m.accepted or m.reason
    with pytest.raises(ValueError, match="position"):
        slgp.match("avoid the red door", position=(0.0, 0.0))
    assert not slgp.match("\xff\xfe nonsense ###")


def test_match_needs_no_models_folder(tmp_path):
    with pytest.raises(FileNotFoundError):
        slgp.match("go through the red door", run_dir=tmp_path / "missing")
