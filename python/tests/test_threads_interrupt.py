"""The GIL is released while planning (threads run episodes side by side with
the same results), and Ctrl-C interrupts a planning call with KeyboardInterrupt."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np

import slgp
from conftest import BUILD, ROOT, small


def test_threads_give_the_results_of_one_thread(models):
    def run(index, out):
        p = small(slgp.Planner("slgp", models, seed=0), samples=64, horizon=15, iterations=2)
        out[index] = p.episode(seed=2, index=index, max_steps=40)

    alone = {}
    for i in range(2):
        run(i, alone)
    together = {}
    threads = [threading.Thread(target=run, args=(i, together)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i in range(2):
        assert np.array_equal(alone[i]["path"], together[i]["path"])


def test_the_gil_is_released_during_a_planning_call(models):
    p = small(slgp.Planner("slgp", models), samples=2000, horizon=30, iterations=5)
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    start = time.perf_counter()
    p.act((12.5, 2.5, 0, 0))
    end = time.perf_counter()
    done.set()
    t.join()
    during = [x for x in ticks if start < x < end]
    # Python ran another thread while the call planned (with the GIL held it could tick at most twice).
    assert len(during) >= 3, (len(during), end - start)


SCRIPT = textwrap.dedent("""
    import sys, time
    import slgp
    p = slgp.Planner("slgp", slgp.Models.bundled())
    p.params.update({"samples": 100000, "horizon": 50, "elites": 20, "iterations": 50})
    print("ready", flush=True)
    t = time.perf_counter()
    try:
        p.act((12.5, 2.5, 0, 0))
        print("finished", flush=True)
    except KeyboardInterrupt:
        print("interrupted", time.perf_counter() - t, flush=True)
    p.params["samples"] = 50
    p.act((12.5, 2.5, 0, 0))  # the planner still works afterwards
    print("usable", flush=True)
    try:
        slgp.evaluate("slgp", episodes=500, threads=2)  # a command in-process
        print("finished", flush=True)
    except KeyboardInterrupt:
        print("command interrupted", flush=True)
""")


def test_ctrl_c_interrupts_a_planning_call():
    env = dict(os.environ, PYTHONPATH=str(BUILD / "python"))
    child = subprocess.Popen([sys.executable, "-c", SCRIPT], stdout=subprocess.PIPE, text=True, cwd=ROOT, env=env)
    assert child.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    sent = time.perf_counter()
    child.send_signal(signal.SIGINT)
    assert child.stdout.readline().startswith("interrupted")
    latency = time.perf_counter() - sent
    assert child.stdout.readline().strip() == "usable"
    time.sleep(1.0)
    child.send_signal(signal.SIGINT)
    out, _ = child.communicate(timeout=120)
    assert out.strip() == "command interrupted", out
    # Far below the minutes the call takes (the figure itself is measured in docs/BENCHMARKS.md).
    assert latency < 30, latency
