"""SLGP Explorer from Python: the simulator, planners, models and calibration.

    import slgp
    env = slgp.Env(slgp.Maze.bundled("colordoor"))
    planner = slgp.Planner("slgp_lang", slgp.Models.bundled())
    planner.set_instruction("go through the red door then the green door")
    obs, info = env.reset(seed=0)
    action = planner.act(obs, info["goal"])

The classes are C++ (the extension slgp._slgp, on pybind11); every planning
call releases the GIL and stops on Ctrl-C with KeyboardInterrupt. Every
command of the `slgp` program is reachable as slgp.command("NAME", ...) and
the common ones as functions (slgp.evaluate, slgp.calibrate, ...), which
return the dictionary `slgp NAME --json` prints. docs/PYTHON.md has the rest.
"""

from ._slgp import (  # noqa: F401
    Env,
    Error,
    IterationReport,
    Match,
    Maze,
    Models,
    Network,
    Params,
    Planner,
    kernels,
    maps_generate,
    match,
    method_description,
    methods,
)
from . import _slgp

__all__ = [
    "Env", "Error", "IterationReport", "Match", "Maze", "Models", "Network", "Params", "Planner",
    "kernels", "maps_generate", "match", "method_description", "methods",
    "command", "command_names", "evaluate", "calibrate",
]


def _flag(name):
    return "--" + name.rstrip("_").replace("_", "-")


def _arguments(positional, options):
    """`slgp` arguments from Python values: key=value → --key value, True → --key,
    False/None → nothing, a list → a comma-joined value (repeated for `set`)."""
    args = [str(p) for p in positional]
    for key, value in options.items():
        if value is None or value is False:
            continue
        flag = _flag(key)
        if value is True:
            args.append(flag)
        elif key == "set" and isinstance(value, dict):
            for k, v in value.items():
                args += [flag, f"{k}={_value(v)}"]
        elif key == "set":
            if isinstance(value, str):
                value = [value]
            if not isinstance(value, (list, tuple)) or not all(isinstance(a, str) for a in value):
                raise ValueError("set= takes {'key': value}, 'key=value' or a list of 'key=value'")
            for assignment in value:
                args += [flag, assignment]
        elif isinstance(value, (list, tuple)):
            args += [flag, ",".join(_value(v) for v in value)]
        else:
            args += [flag, _value(value)]
    return args


def _value(value):
    import os
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, Maze):
        raise ValueError("a command takes a map as a file path (slgp.Maze.load(path) reads one)")
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return str(value)


def command_names():
    """Every subcommand path of `slgp` ('env', 'env step', 'data info', ...)."""
    return list(_slgp._command_names())


def command(name, *positional, json=True, **options):
    """Runs `slgp NAME ...` in this process and returns what it printed with --json
    (one document, a list of several, or None), raising slgp.Error, ValueError
    or KeyboardInterrupt as the program would exit 1, 1 or 130.

        slgp.command("maps generate", seed=3, count=5, out="maps/")
        slgp.command("data info", run="runs/x")
    """
    path = name.split()
    names = _slgp._command_names()
    if " ".join(path) not in names:
        import difflib
        near = difflib.get_close_matches(" ".join(path), names, n=3)
        hint = f"; did you mean {', '.join(near)}?" if near else ""
        raise ValueError(f"no command 'slgp {name}'{hint} (slgp.command_names() lists them)")
    args = path + _arguments(positional, options)
    if json:
        args.append("--json")
    outcome = _slgp._run_command(args)
    if outcome["help"]:
        return outcome["help"]
    documents = outcome["json"]
    if outcome["exit_code"] not in (0, 3):
        raise Error(f"slgp {name} exited with {outcome['exit_code']}")
    if not documents:
        return None
    return documents[0] if len(documents) == 1 else documents


def _command_function(name, doc, json=True):
    def run(*positional, **options):
        return command(name, *positional, json=json, **options)
    run.__name__ = name.replace(" ", "_").replace("-", "_")
    run.__doc__ = f"`slgp {name}` in this process: {doc}. Keyword arguments are its flags."
    return run


def evaluate(methods="slgp", episodes=None, per_route=None, seed=None, map=None, **options):
    """MPC episodes per method (`slgp evaluate --json`): the same dictionary.

    methods: a name or a list; map: a map file; other flags as keywords
    (threads=2, constraint_episodes=30, run="runs/x", set={"samples": 500}).
    """
    if not isinstance(methods, str):
        methods = ",".join(methods)
    return command("evaluate", methods=methods, episodes=episodes, per_route=per_route, seed=seed, map=map, **options)


def calibrate(out, **options):
    """Planner-induced calibration (`slgp calibrate --json`): writes OUT/report.json,
    report.md and, when certified, threshold.json; returns the report."""
    return command("calibrate", out=out, **options)


# The other commands of the README's table, each as a function.
_COMMANDS = {
    "env": ("env", "the map's geometry"),
    "env_step": ("env step", "the simulator from the command line"),
    "check_map": ("env check-map", "check a map file: what it describes, which routes have a safe corridor"),
    "maps_generate_files": ("maps generate", "random valid maps written to a folder"),
    "prepare": ("prepare", "a map's own models in one command"),
    "train_general": ("train-general", "the map-general models"),
    "collect": ("collect", "a random-policy dataset"),
    "data_info": ("data info", "counts, label fractions and coverage of a dataset"),
    "train_wm": ("train-wm", "the latent action VAE, then the action decoder"),
    "train_clf": ("train-clf", "the safety classifier"),
    "plan": ("plan", "one planning call, iteration by iteration"),
    "safemass": ("safemass", "safe mass per CEM iteration (Figure 3)"),
    "samplecomplexity": ("samplecomplexity", "Table 4's bounds"),
    "render_demo": ("render-demo", "one PNG of each figure kind through EGL"),
    "train_lang": ("train-lang", "the language aligner"),
    "match_command": ("match", "an instruction matched to routes, as `slgp match --json` prints it"),
    "reproduce": ("reproduce", "the whole pipeline for a set of seeds"),
    "dagger": ("dagger", "DAgger refinement of the classifier"),
    "report": ("report", "merge seed folders of reproduce into one report"),
}
for _name, (_command, _doc) in _COMMANDS.items():
    globals()[_name] = _command_function(_command, _doc)
    __all__.append(_name)
explore = _command_function("explore", "the explorer (script=FILE prints a transcript)", json=False)
__all__.append("explore")

from . import gym as _gym  # noqa: E402  (registers slgp/Maze-v0 when gymnasium is installed)

_gym.register()
