"""Quickstart: an instructed episode on ColorDoor, its path, and one CEM
iteration's samples, plotted with matplotlib when it is installed.

    PYTHONPATH=build/python python3 python/examples/quickstart.py [--out FIGURE.png]
"""

import argparse

import numpy as np

import slgp


def run_episode(planner, env, seed):
    """The MPC loop in Python: plan from the true state, execute, repeat."""
    obs, info = env.reset(seed=seed)
    planner.reset()
    path = [obs]
    while True:
        action = planner.act(obs, info["goal"])
        obs, reward, terminated, truncated, info = env.step(action)
        path.append(obs)
        if terminated or truncated:
            return np.array(path), info, terminated


def plot(maze, path, report, step, out):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed (apt-get install python3-matplotlib): no figure")
        return
    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    ax.imshow(maze.grid, origin="lower", cmap="Greys", extent=(0, maze.width, 0, maze.height), alpha=0.8)
    shade = np.ma.masked_where(maze.wall_adjacent == 0, maze.wall_adjacent)
    ax.imshow(shade, origin="lower", cmap="Oranges", vmin=0, vmax=3, extent=(0, maze.width, 0, maze.height), alpha=0.4)
    palette = {"green": "tab:green", "blue": "tab:blue", "red": "tab:red", "yellow": "gold"}
    for wall in maze.walls:
        for door in wall["doors"]:
            ax.add_patch(plt.Rectangle((door["first_column"], wall["row"]), door["width"], 1,
                                       color=palette.get(door["color"], "purple")))
    ax.plot(path[:, 0], path[:, 1], color="tab:purple", lw=2.0, label="executed path")
    ax.set_xlim(0, maze.width), ax.set_ylim(0, maze.height), ax.set_aspect("equal")
    # The iteration's rollouts span about a cell: an inset shows them.
    inset = ax.inset_axes([0.07, 0.07, 0.29, 0.29])
    for a in (ax, inset):
        for sample in report.samples:
            a.plot(sample[:, 0], sample[:, 1], color="0.55", lw=0.4, alpha=0.5)
        for elite in report.elites:
            a.plot(elite[:, 0], elite[:, 1], color="tab:orange", lw=0.9)
        a.plot(report.elite_mean[:, 0], report.elite_mean[:, 1], "--", color="black", lw=1.5,
               label="elite mean" if a is ax else None)
    inset.plot(path[:, 0], path[:, 1], color="tab:purple", lw=2.0)
    lo, hi = report.samples.reshape(-1, 2).min(axis=0), report.samples.reshape(-1, 2).max(axis=0)
    pad = 0.15 * max(hi - lo)
    inset.set_xlim(lo[0] - pad, hi[0] + pad), inset.set_ylim(lo[1] - pad, hi[1] + pad)
    inset.set_aspect("equal"), inset.set_xticks([]), inset.set_yticks([])
    ax.indicate_inset_zoom(inset, edgecolor="0.3")
    ax.set_title(f"slgp_lang, 'red then green': the episode and CEM iteration {report.iteration} at step {step}\n"
                 f"{len(report.samples)} samples (grey), {len(report.elites)} elites (orange)", fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="quickstart.png", help="where to write the figure")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    models = slgp.Models.bundled()
    print(models)
    planner = slgp.Planner("slgp_lang", models, seed=args.seed)
    match = planner.set_instruction("go through the red door then the green door")
    print("instruction:", match.describe())

    env = slgp.Env(models.maze)
    path, info, reached = run_episode(planner, env, args.seed)
    print(f"episode: {'reached the goal' if reached else 'did not reach the goal'} in {len(path) - 1} steps, "
          f"route {info['route']} ({models.maze.route_colors(info['route']) if info['route'] >= 0 else '-'})")

    # One CEM iteration from a state of the episode, for the figure.
    step = len(path) // 3
    planner.begin(path[step], info["goal"])
    report = planner.iterate()
    print(report)
    plot(models.maze, path, report, step, args.out)


if __name__ == "__main__":
    main()
