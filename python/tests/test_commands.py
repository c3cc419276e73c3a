"""Commands in-process: slgp.evaluate, slgp.calibrate and slgp.command return
what `slgp COMMAND --json` prints, with the CLI's errors."""

import json
import re

import numpy as np
import pytest

import slgp
from conftest import ROOT, run_program

TIMING = re.compile(r"(^|_)(ms|seconds|milliseconds|wall|cpu|elapsed)($|_)")


def without_timings(value):
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if not TIMING.search(k)}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value


def test_evaluate_returns_the_programs_dictionary(slgp_program):
    ours = slgp.evaluate("reference", episodes=2, seed=5, threads=1)
    theirs = json.loads(run_program(slgp_program, "evaluate", "--methods", "reference", "--episodes", "2",
                                    "--seed", "5", "--threads", "1", "--json"))
    assert without_timings(ours) == without_timings(theirs)


def test_evaluate_with_learned_models_and_settings():
    out = slgp.evaluate(["slgp", "cem"], episodes=1, seed=1, set={"samples": 64, "horizon": 10}, max_steps=20)
    text = json.dumps(out)
    assert "slgp" in text and "cem" in text


def test_calibrate_writes_its_report(tmp_path):
    slgp.collect(out=tmp_path / "data.bin", transitions=3000, seed=0)
    info = slgp.data_info(tmp_path / "data.bin")
    assert "3000" in json.dumps(info)
    report = slgp.calibrate(tmp_path / "calib", data=tmp_path / "data.bin", samples=1500, max_rounds=1, max_steps=100, target_fsr=0.02, set={"samples": 64, "horizon": 10},
                            no_open_loop=True)
    assert report is not None and (tmp_path / "calib" / "report.json").exists()


def test_every_command_of_the_readme_is_reachable():
    readme = (ROOT / "README.md").read_text()
    table = readme[readme.index("## What works today"):readme.index("### Exit codes")]
    names = set(slgp.command_names())
    for cmd in re.findall(r"`slgp ([a-z][a-z-]*(?: [a-z][a-z-]*)?)", table):
        words = cmd.split()
        assert " ".join(words[:2]) in names or words[0] in names, cmd


def test_command_errors():
    with pytest.raises(ValueError, match="did you mean"):
        slgp.command("evalute")
    with pytest.raises(ValueError):
        slgp.command("evaluate", episodez=3)
    with pytest.raises(ValueError):
        slgp.command("evaluate", episodes="many")
    with pytest.raises(slgp.Error, match="unknown|known"):
        slgp.evaluate("nope", episodes=1)
    with pytest.raises(ValueError):
        slgp.command("env", map=slgp.Maze.bundled())


def test_small_commands():
    assert slgp.check_map(ROOT / "assets/maps/four-doors.map") is not None
    table = slgp.samplecomplexity()
    assert table is not None
    geometry = slgp.env(map=ROOT / "assets/maps/three-walls.map")
    assert "walls" in json.dumps(geometry)
    assert "explore" in slgp.command("explore", help=True, json=False)


def test_weights_changed_in_python_are_saved_and_certified(tmp_path):
    models = slgp.Models.bundled()
    sd = models.classifier.state_dict()
    sd["net.6.bias"] = sd["net.6.bias"] - 0.5
    models.classifier.load_state_dict(sd)
    assert not models.calibrated
    run = tmp_path / "run"
    models.save(run)
    again = slgp.Models.load(run, calibration="uncalibrated")
    states = np.array([[12.5, 2.5, 0, 0], [9.5, 8.5, 0.5, 0]], np.float32)
    latents = np.zeros((2, 2), np.float32)
    assert np.array_equal(again.classifier(states, latents), models.classifier(states, latents))
    with pytest.raises(slgp.Error, match="threshold|calib"):
        slgp.Models.load(run)  # no certified τ yet: planning commands refuse
    slgp.collect(out=run / "dataset.bin", transitions=3000, seed=0)
    slgp.calibrate(run / "calib", run=run, samples=1500, max_rounds=1, max_steps=100, target_fsr=0.02,
                   set={"samples": 64, "horizon": 10}, no_open_loop=True)
    certified = slgp.Models.load(run)
    assert certified.calibrated and "calib" in certified.threshold_source
