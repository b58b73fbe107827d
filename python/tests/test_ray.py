"""`grasplab.ray.sweep` on a local Ray cluster writes the files `sim` writes for the same
run, byte for byte, and resumes a run a dead driver left (issue 16)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from test_runs import SCENE_ARGS, _files, _sim

# Ray is optional: without it these tests skip, unless GRASPLAB_REQUIRE_RAY=1 (as
# python/ci.sh sets) makes a missing Ray a failure.
if os.environ.get("GRASPLAB_REQUIRE_RAY") == "1":
    import ray
else:
    ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def local_ray():
    """A local Ray cluster of 2 CPUs for this module's tests."""
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_a_ray_sweep_equals_sim(sim: Path, tmp_path: Path, local_ray: None) -> None:
    import grasplab.ray

    args = ["--trials", "2", "--sweep", "0,3", "--seed", "7"]
    _sim(sim, [*SCENE_ARGS, *args], tmp_path / "cli")
    progress: list[tuple[int, int]] = []
    report = grasplab.ray.sweep(
        SCENE_ARGS,
        tmp_path / "ray",
        trials=2,
        sweep_mm=[0, 3],
        seed=7,
        chunk=3,
        on_chunk=lambda done, total: progress.append((done, total)),
    )
    assert report["kind"] == "sweep"
    assert progress[-1] == (16, 16)
    assert _files(tmp_path / "cli") == _files(tmp_path / "ray")


def test_a_ray_batch_resumes_and_equals_sim(sim: Path, tmp_path: Path, local_ray: None) -> None:
    import grasplab.ray

    args = ["--trials", "3", "--loop", "both", "--seed", "2"]
    _sim(sim, [*SCENE_ARGS, *args], tmp_path / "cli")
    # A driver that died after a few chunks: part of the journal is there.
    run = grasplab.Run(SCENE_ARGS, trials=3, loop="both", seed=2)
    journal = run.open_journal(tmp_path / "ray")
    for line in run.run_jobs([0, 5, 9]):
        journal.append(line)
    del journal
    report = grasplab.ray.sweep(
        SCENE_ARGS, tmp_path / "ray", trials=3, loop="both", seed=2, chunk=2, resume=True
    )
    assert report["kind"] == "batch"
    assert _files(tmp_path / "cli") == _files(tmp_path / "ray")
