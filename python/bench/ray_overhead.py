"""Ray's overhead on a sweep: the same run by `sim` and by `grasplab.ray.sweep`,
alternating, on this machine; prints wall times, ratios, peak memory, and whether every
result file is byte-identical (issue 16's measurement).

    python python/bench/ray_overhead.py --sim "$CARGO_TARGET_DIR/release/sim" \
        --trials 45 --sweep 0,3 --rounds 2 $(ls scenes/*.toml | grep -v default)

Run it from the repository root in an environment with the package and Ray installed
(`pip install './python[ray]'`). Ray runs locally on `--cpus` CPUs (default: the machine's;
`sim` uses every core too). Memory: `sim`'s peak RSS (GNU time), and the peak of the sum
of every Ray process's RSS (driver, raylet, GCS, workers), sampled every 0.2 s.
"""

from __future__ import annotations

import argparse
import filecmp
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path


def sim_run(sim: str, scenes: list[str], args: list[str], out: Path) -> tuple[float, int]:
    """`sim`'s wall time and peak RSS. The RSS comes from GNU time (`/usr/bin/time`): a
    child forked from this process would count this Python's pages (Ray loaded) until it
    execs."""
    start = time.perf_counter()
    proc = subprocess.run(
        ["/usr/bin/time", "-f", "%M", sim, *scenes, *args, "--no-rrd", "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        check=False,
    )
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"sim failed: {proc.stderr.strip()}")
    return wall, int(proc.stderr.strip().splitlines()[-1]) * 1024


def ray_rss_bytes() -> int:
    """The summed RSS of every process whose command line names Ray."""
    total = 0
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")
            if "ray" not in cmd and "gcs_server" not in cmd:
                continue
            for line in Path(f"/proc/{pid}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1]) * 1024
        except OSError:
            continue
    return total


def same_files(a: Path, b: Path) -> bool:
    names = sorted(p.name for p in a.iterdir() if not p.name.startswith("journal"))
    other = sorted(p.name for p in b.iterdir() if not p.name.startswith("journal"))
    return names == other and all(filecmp.cmp(a / n, b / n, shallow=False) for n in names)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenes", nargs="+")
    ap.add_argument("--sim", required=True, help="the sim binary of the same build")
    ap.add_argument("--trials", type=int, default=45)
    ap.add_argument("--sweep", default="0,3")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--chunk", type=int, default=8)
    ap.add_argument("--cpus", type=int, default=os.cpu_count())
    a = ap.parse_args()

    import ray

    import grasplab.ray

    sigmas = [float(s) for s in a.sweep.split(",")]
    scratch = Path(tempfile.mkdtemp(prefix="ray-overhead-"))
    ray_start = time.perf_counter()
    ray.init(num_cpus=a.cpus, include_dashboard=False, log_to_driver=False)
    print(f"ray.init: {time.perf_counter() - ray_start:.1f} s", flush=True)
    rows = []
    for r in range(a.rounds):
        cli, via_ray = scratch / f"cli{r}", scratch / f"ray{r}"
        t_sim, rss_sim = sim_run(
            a.sim, a.scenes, ["--trials", str(a.trials), "--sweep", a.sweep], cli
        )
        peak = [0]
        done = threading.Event()

        def sample() -> None:
            while not done.is_set():
                peak[0] = max(peak[0], ray_rss_bytes())
                time.sleep(0.2)

        sampler = threading.Thread(target=sample)
        sampler.start()
        start = time.perf_counter()
        grasplab.ray.sweep(
            a.scenes, via_ray, trials=a.trials, sweep_mm=sigmas, chunk=a.chunk
        )
        t_ray = time.perf_counter() - start
        done.set()
        sampler.join()
        same = same_files(cli, via_ray)
        rows.append((t_sim, t_ray))
        print(
            f"round {r + 1}: sim {t_sim:.1f} s (peak RSS {rss_sim / 1e6:.1f} MB), "
            f"ray {t_ray:.1f} s (Ray's processes {peak[0] / 1e6:.0f} MB): "
            f"ratio {t_ray / t_sim:.3f}; files {'identical' if same else 'DIFFER'}",
            flush=True,
        )
        if not same:
            sys.exit(1)
    ratios = sorted(t_ray / t_sim for t_sim, t_ray in rows)
    print(f"ray / sim wall time: median {ratios[len(ratios) // 2]:.3f}, all {ratios}")
    ray.shutdown()
    shutil.rmtree(scratch)


if __name__ == "__main__":
    main()
