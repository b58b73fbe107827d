"""Runs past one process: `Run`, `Journal` and `finish` write the files `sim` writes for
the same run, byte for byte, whatever order and chunks the jobs run in (issue 16)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

import grasplab
from conftest import SCENES

# Result files only: the journals hold the same trials in completion order.
def _files(root: Path) -> dict[str, bytes]:
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file() and not p.name.startswith("journal"):
            out[str(p.relative_to(root))] = p.read_bytes()
    return out


def _sim(sim: Path, args: list[str], out: Path) -> str:
    proc = subprocess.run(
        [str(sim), *args, "--out", str(out)], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


# Paths as `sim` is given them: the result files name each scene by its path.
SCENE_ARGS = [str(SCENES / "triangle.toml"), str(SCENES / "box.toml")]


def test_a_run_by_hand_equals_sim(sim: Path, tmp_path: Path) -> None:
    _sim(sim, [*SCENE_ARGS, "--trials", "2", "--loop", "both", "--seed", "4"], tmp_path / "cli")
    run = grasplab.Run(SCENE_ARGS, trials=2, loop="both", seed=4)
    assert len(run) == 8
    journal = run.open_journal(tmp_path / "py")
    assert journal.pending == list(range(8)) and journal.done == 0
    # Any order, any chunking: the files are the same.
    for chunk in ([7, 2], [0, 1, 3], [6, 5, 4]):
        for line in run.run_jobs(chunk):
            journal.append(line)
    report = run.finish(tmp_path / "py")
    assert report["kind"] == "batch"
    assert [r["label"] for r in report["reports"]] == ["triangle", "box", "suite"]
    assert _files(tmp_path / "cli") == _files(tmp_path / "py")


def test_bad_runs_and_lines_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="trials: expected 1 to 10000"):
        grasplab.Run(SCENE_ARGS, trials=0)
    with pytest.raises(ValueError, match="given twice"):
        grasplab.Run(SCENE_ARGS, sweep_mm=[1.0, 1.0])
    with pytest.raises(ValueError, match="loop must be"):
        grasplab.Run(SCENE_ARGS, loop="sideways")
    with pytest.raises(grasplab.SceneError):
        grasplab.Run([str(tmp_path / "missing.toml")])
    run = grasplab.Run(SCENE_ARGS[:1], trials=2)
    with pytest.raises(ValueError, match="job 5 of a run of 2 jobs"):
        run.run_jobs([5])
    journal = run.open_journal(tmp_path)
    with pytest.raises(ValueError, match="not a journal line"):
        journal.append('{"job": 0}\n')
    # Incomplete: finishing names what is missing.
    journal.append(run.run_jobs([1])[0])
    with pytest.raises(grasplab.GrasplabError, match="1 of 2 jobs are in no journal"):
        run.finish(tmp_path)
    # A journal of another run is not resumed.
    other = grasplab.Run(SCENE_ARGS[:1], trials=3)
    with pytest.raises(grasplab.GrasplabError, match="--trials 2 there, 3 here"):
        other.open_journal(tmp_path, resume=True)
    resumed = run.open_journal(tmp_path, resume=True)
    assert resumed.pending == [0] and resumed.done == 1


