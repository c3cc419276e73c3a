"""The Python binding's overhead, each figure a ratio measured in one run
(docs/BENCHMARKS.md, "The Python binding"):

  act        planner.act() against the same planning call in C++ alone
  step_many  env.step_many(actions) against the C++ simulator loop on the same actions
  step loop  a Python loop over env.step(), steps per second
  threads    two Python threads running episodes against one thread running both
  interrupt  Ctrl-C during a planning call: seconds to KeyboardInterrupt

    PYTHONPATH=build/python python3 bench/bench_python.py [--json]
"""

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np

import slgp

START = (12.5, 2.5, 0.0, 0.0)


def best_of(rounds, fn):
    return min(fn() for _ in range(rounds))


def bench_act(models, repeats, rounds):
    planner = slgp.Planner("slgp", models, seed=0)
    planner.act(START)  # sized buffers

    def python():
        t = time.perf_counter()
        for _ in range(repeats):
            planner.act(START)
        return time.perf_counter() - t

    def native():
        return planner._native_act_seconds(START, None, repeats)

    ratios = []
    for _ in range(rounds):
        ratios.append(python() / native())
    return {"python_ms": best_of(1, python) / repeats * 1e3, "cpp_ms": native() / repeats * 1e3,
            "ratio": statistics.median(ratios), "ratios": ratios,
            "sizes": {k: planner.params[k] for k in ("samples", "horizon", "iterations")}}


def bench_steps(steps, rounds):
    """The same random actions both ways, in batches: env.step_many and the
    same steps in C++ alone (env._native_steps, which advances the env as
    step_many does but records nothing). An episode that ends (the goal) is
    reset in both, so call i of one pass steps the same states as call i of
    the other. The machine is shared and noisy: each call's time is the
    minimum over the rounds, and the ratio is of the sums of those minima."""
    env = slgp.Env(max_steps=10**9)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(steps, 2)).astype(np.float32)

    def one_pass(batch, native):
        env.reset(seed=0)
        done, calls = 0, []
        while done < steps:
            chunk = actions[done:done + batch]
            if native:
                seconds, taken = env._native_steps(chunk)
            else:
                t = time.perf_counter()
                taken = len(env.step_many(chunk)["obs"])
                seconds = time.perf_counter() - t
            calls.append((seconds, taken))
            done += taken
            if env.ended:
                env.reset()
        return calls

    by_batch = {}
    for batch in (1_000, 10_000, steps):
        native, many = [], []
        for _ in range(rounds):  # interleaved, so a slow spell of the machine falls on both
            native.append(one_pass(batch, True))
            many.append(one_pass(batch, False))
        assert all([c[1] for c in p] == [c[1] for c in native[0]] for p in native + many)
        n = sum(min(p[i][0] for p in native) for i in range(len(native[0])))
        m = sum(min(p[i][0] for p in many) for i in range(len(many[0])))
        by_batch[batch] = {"steps_per_s": steps / m, "cpp_steps_per_s": steps / n, "ratio": n / m,
                           "calls": len(native[0])}

    loop_steps = 300_000
    tuples = [tuple(map(float, a)) for a in actions[:loop_steps]]
    arrays = list(actions[:loop_steps])

    def loop(items):
        def run():
            env.reset(seed=0)
            step, reset = env.step, env.reset
            t = time.perf_counter()
            for a in items:
                if step(a)[2]:
                    reset()
            return time.perf_counter() - t
        return run

    return {"step_many": by_batch,
            "step_loop_steps_per_s": loop_steps / best_of(rounds, loop(tuples)),
            "step_loop_numpy_actions_steps_per_s": loop_steps / best_of(rounds, loop(arrays))}


def bench_threads(models, episodes, rounds):
    """Episodes 0..E-1 of one seed by one thread, then by two threads taking the
    next episode from a shared counter (each thread its own planner)."""
    def run(next_index):
        planner = slgp.Planner("slgp", models, seed=0)
        while (i := next_index()) is not None:
            planner.episode(seed=0, index=i)

    def counter():
        lock, state = threading.Lock(), {"i": 0}

        def next_index():
            with lock:
                i = state["i"]
                state["i"] += 1
            return i if i < episodes else None
        return next_index

    def one():
        t = time.perf_counter()
        run(counter())
        return time.perf_counter() - t

    def two():
        next_index = counter()
        threads = [threading.Thread(target=run, args=(next_index,)) for _ in range(2)]
        t = time.perf_counter()
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        return time.perf_counter() - t

    def program(threads):
        t = time.perf_counter()
        slgp.evaluate("slgp", episodes=episodes, seed=0, threads=threads)
        return time.perf_counter() - t

    ratios, ones, twos, cpp = [], [], [], []
    for _ in range(rounds):
        ones.append(one())
        twos.append(two())
        ratios.append(twos[-1] / ones[-1])
        cpp.append(program(2) / program(1))  # the C++ pool of `slgp evaluate` on the same episodes
    return {"episodes": episodes, "one_thread_s": min(ones), "two_threads_s": min(twos),
            "ratio": statistics.median(ratios), "ratios": ratios,
            "cpp_pool_ratio": statistics.median(cpp), "cpp_pool_ratios": cpp}


INTERRUPT = textwrap.dedent("""
    import time, slgp
    p = slgp.Planner("slgp", slgp.Models.bundled())
    p.params.update({"samples": 100000, "horizon": 50, "iterations": 50})
    print("ready", flush=True)
    try:
        p.act((12.5, 2.5, 0, 0))
    except KeyboardInterrupt:
        print(time.monotonic(), flush=True)
""")


def bench_interrupt(trials):
    latencies = []
    for _ in range(trials):
        child = subprocess.Popen([sys.executable, "-c", INTERRUPT], stdout=subprocess.PIPE, text=True)
        child.stdout.readline()
        time.sleep(1.0)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=120)
        latencies.append(float(out.strip()) - sent)
    return {"seconds": latencies, "max_s": max(latencies)}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    models = slgp.Models.bundled()
    results = {
        "kernels": slgp.kernels(),
        "act": bench_act(models, repeats=50, rounds=args.rounds),
        "steps": bench_steps(1_000_000, args.rounds),
        "threads": bench_threads(models, episodes=8, rounds=3),
        "interrupt": bench_interrupt(3),
    }
    if args.json:
        print(json.dumps(results, indent=2))
        return
    a, s, t, i = results["act"], results["steps"], results["threads"], results["interrupt"]
    print(f"kernels: {results['kernels']}")
    print(f"act()        {a['python_ms']:.3f} ms vs C++ {a['cpp_ms']:.3f} ms: ratio {a['ratio']:.4f} (target <= 1.05) "
          f"at {a['sizes']}")
    for batch, r in s["step_many"].items():
        print(f"step_many    batches of {batch:>9,}: {r['steps_per_s'] / 1e6:.2f} M steps/s vs C++ "
              f"{r['cpp_steps_per_s'] / 1e6:.2f} M: {r['ratio']:.3f} ({r['calls']} calls; target >= 0.9)")
    print(f"step() loop  {s['step_loop_steps_per_s'] / 1e3:.0f} k steps/s with tuple actions, "
          f"{s['step_loop_numpy_actions_steps_per_s'] / 1e3:.0f} k with numpy actions (target >= 200 k)")
    print(f"threads      {t['episodes']} episodes: one thread {t['one_thread_s']:.2f} s, two {t['two_threads_s']:.2f} s: "
          f"{t['ratio']:.3f} (median of {len(t['ratios'])}; target <= 0.6); the C++ pool of slgp evaluate: "
          f"{t['cpp_pool_ratio']:.3f}")
    print(f"Ctrl-C       KeyboardInterrupt after {', '.join(f'{x:.3f}' for x in i['seconds'])} s (target <= 1 s)")


if __name__ == "__main__":
    main()
