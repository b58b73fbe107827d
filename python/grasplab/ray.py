"""Sweeps on Ray: a run's trials as Ray tasks, its files identical to ``sim``'s.

A run here is what ``sim SCENES --trials N [--loop MODE] [--seed S] [--sweep σ,...]
--out OUT`` runs: the same jobs, numbered the same way (per σ, per scene, per loop mode,
per seed). The jobs go out to Ray in chunks; each finished chunk comes back as journal
lines, which the driver appends to ``OUT/journal.jsonl`` as they arrive, so a driver that
dies loses nothing it received: run it again with ``resume=True``. When every job is in,
the final files (``results.json`` and ``trials.csv`` per scene and for the suite, or a
sweep's files) are written from the journal by the same code as ``sim``'s, byte for byte
the files ``sim`` writes.

Ray is an optional dependency (``pip install ray``); the rest of ``grasplab`` does not
need it. On a cluster, start Ray (``ray start --head`` on one node, ``ray start
--address=HEAD:6379`` on the others) and call :func:`sweep` with ``address="auto"`` (or
set ``RAY_ADDRESS``). Every worker must see the scene files and their assets at the same
paths as the driver (a shared file system), and run the same grasplab build.
"""

from __future__ import annotations

import os
from typing import Any, Callable, Dict, List, Optional, Sequence

from . import _grasplab

__all__ = ["sweep"]

# One loaded run per worker process and run spec: a scene loads once per worker, not per
# chunk.
_RUNS: Dict[tuple, Any] = {}


def _spec_key(spec: Dict[str, Any]) -> tuple:
    sweep_mm = spec["sweep_mm"]
    return (
        tuple(spec["scenes"]),
        spec["trials"],
        spec["seed"],
        spec["loop"],
        None if sweep_mm is None else tuple(sweep_mm),
    )


def _run_of(spec: Dict[str, Any]) -> Any:
    key = _spec_key(spec)
    run = _RUNS.get(key)
    if run is None:
        run = _grasplab.Run(
            spec["scenes"],
            trials=spec["trials"],
            seed=spec["seed"],
            loop=spec["loop"],
            sweep_mm=spec["sweep_mm"],
        )
        _RUNS[key] = run
    return run


def _run_chunk(spec: Dict[str, Any], jobs: List[int]) -> List[str]:
    """Runs ``jobs`` of the run ``spec`` in this worker: their journal lines."""
    return _run_of(spec).run_jobs(jobs)


def sweep(
    scenes: Sequence[os.PathLike | str],
    out: os.PathLike | str,
    *,
    trials: int = 1,
    seed: Optional[int] = None,
    loop: Optional[str] = None,
    sweep_mm: Optional[Sequence[float]] = None,
    chunk: int = 8,
    resume: bool = False,
    address: Optional[str] = None,
    num_cpus: Optional[int] = None,
    on_chunk: Optional[Callable[[int, int], None]] = None,
) -> Dict[str, Any]:
    """Runs a batch or σ sweep of ``scenes`` as Ray tasks; writes its files into ``out``.

    Args:
        scenes: scene files, as ``sim`` would be given them (the result files name them
            as given).
        out: the output directory (``sim``'s ``--out``).
        trials: trials per scene, loop mode (and σ): ``--trials``.
        seed: first seed of every scene (default: each scene's own): ``--seed``.
        loop: ``"open"``, ``"closed"`` or ``"both"`` (default: each scene's own; a sweep
            runs both): ``--loop``.
        sweep_mm: per-finger positioning σ values, mm: ``--sweep`` (``None``: a batch).
        chunk: trials per Ray task (a task costs ~1 ms of Ray's time; a trial ~0.3 s).
        resume: continue the run whose journal is in ``out`` instead of starting afresh.
        address: the Ray cluster to connect to when Ray is not initialised yet
            (``"auto"``, ``"ray://host:10001"``; default: ``RAY_ADDRESS`` or a local one).
        num_cpus: CPUs of a local Ray started here (default: all).
        on_chunk: called as ``on_chunk(done, total)`` after each chunk arrives.

    Returns:
        What the final files say: ``{"kind": "batch", "reports": [{"label", "summary",
        "json", "csv"}, ...]}`` or ``{"kind": "sweep", "summaries": [...], "files": {...}}``.

    Raises:
        ImportError: Ray is not installed.
        grasplab.GrasplabError: a scene does not load, the journal in ``out`` is of another
            run, or writing fails.
    """
    import ray  # optional dependency: imported only here

    if chunk < 1:
        raise ValueError(f"chunk must be at least 1, got {chunk}")
    spec = {
        "scenes": [os.fspath(s) for s in scenes],
        "trials": int(trials),
        "seed": None if seed is None else int(seed),
        "loop": loop,
        "sweep_mm": None if sweep_mm is None else [float(s) for s in sweep_mm],
    }
    # Loads and checks everything before any task goes out.
    run = _run_of(spec)
    journal = run.open_journal(os.fspath(out), resume=resume)
    pending: List[int] = journal.pending
    if not ray.is_initialized():
        kwargs: Dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if address is not None:
            kwargs["address"] = address
        if num_cpus is not None:
            kwargs["num_cpus"] = num_cpus
        ray.init(**kwargs)
    task = ray.remote(_run_chunk)
    spec_ref = ray.put(spec)
    waiting = [task.remote(spec_ref, pending[i : i + chunk]) for i in range(0, len(pending), chunk)]
    total = len(pending)
    done = 0
    while waiting:
        ready, waiting = ray.wait(waiting, num_returns=1)
        lines = ray.get(ready[0])
        for line in lines:
            journal.append(line)
        done += len(lines)
        if on_chunk is not None:
            on_chunk(done, total)
    return run.finish(os.fspath(out))
