"""The GIL is released while a trial runs: other Python threads keep running, and trials
in several threads run in parallel and give the results they give alone."""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor

import grasplab


def _longest_stall(work) -> tuple[float, float]:
    """Runs `work` in another thread while this one keeps running Python, and returns the
    longest time this thread could not run (between two iterations of its loop) and how
    long the work took, seconds.

    This thread is already spinning when the work starts, so a call that held the GIL
    would stall it for the whole call."""
    go = threading.Event()
    done = threading.Event()
    span = {}

    def run() -> None:
        go.wait()
        t0 = time.perf_counter()
        work()
        span["s"] = time.perf_counter() - t0
        done.set()

    t = threading.Thread(target=run)
    t.start()
    go.set()
    last = time.perf_counter()
    stall = 0.0
    while not done.is_set():
        now = time.perf_counter()
        stall = max(stall, now - last)
        last = now
    t.join()
    return stall, span["s"]


def test_python_runs_while_a_trial_runs(default_scene: grasplab.Scene) -> None:
    # Three trials (≈ 1 s): were the GIL held through each, this thread would stall for
    # a whole trial at least three times. Released, it runs on (a stall is the OS's
    # scheduling, milliseconds).
    stall, seconds = _longest_stall(lambda: [default_scene.run_trial(s) for s in (1, 2, 3)])
    assert seconds > 0.1
    assert stall < seconds / 6, (stall, seconds)


def test_python_runs_while_observing_planning_and_rendering(
    default_scene: grasplab.Scene, tmp_path
) -> None:
    for work in (
        lambda: [default_scene.observe_trial(s) for s in (1, 2)],
        lambda: [default_scene.run_trial(s, record=tmp_path / "t.rrd") for s in (1, 2)],
        lambda: [default_scene.plan(seed=s) for s in (1, 2, 3, 4)],
    ):
        stall, seconds = _longest_stall(work)
        assert stall < seconds / 4, (stall, seconds)


def test_trials_in_threads_finish_with_their_sequential_results(
    default_scene: grasplab.Scene,
) -> None:
    seeds = [1, 2, 3, 4]
    alone = [default_scene.run_trial(s) for s in seeds]
    triangle = grasplab.Scene.load("scenes/triangle.toml")
    with ThreadPoolExecutor(max_workers=2) as pool:
        # One scene shared by the threads, and another scene at the same time.
        shared = list(pool.map(default_scene.run_trial, seeds))
        other = pool.submit(triangle.run_trial, 2)
        assert other.result(timeout=300) == triangle.run_trial(2)
    assert shared == alone
