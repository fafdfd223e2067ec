"""Benchmarks of the Python package (docs/benchmarks.md, "Python").

    python python/bench.py [--json FILE] [--repeat R] [--batch] [--batch-jobs N]

1. Python overhead of ``Simulation.step()``: a tiny scene (a 5 × 5 particle
   square falling onto a plane) stepped N times by a Python loop of
   ``sim.step()``; the engine's own time per step is the report's
   ``wall_s`` (timed inside ``muslin_core::Simulation::step``), so
   overhead = loop time per call − engine time per step. ``sim.step(N)``
   (one call, the loop in Rust) is shown beside it.
2. ``--batch``: N GarmentCodeData samples (../shared/assets) sewn at 4 cm
   for 1 s simulated on the 10 000-face body, one after another in this
   process (all cores to each job) and with ``muslin.batch.run`` on the
   local engine (one process per core, one thread each); wall times
   include starting the worker processes.

Medians of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Dict, List

# Run as a script, python/ itself would come first on the path and shadow the
# installed package (the source tree has no compiled extension).
if sys.path and Path(sys.path[0]).resolve() == Path(__file__).resolve().parent:
    sys.path.pop(0)

import muslin  # noqa: E402
import muslin.batch  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SHARED = Path(os.environ.get("MUSLIN_ASSETS", ROOT.parent / "shared" / "assets"))


def tiny_scene() -> muslin.Scene:
    scene = muslin.Scene(name="tiny", dt=1.0 / 600.0)
    scene.add_piece("square", rectangle=(0.1, 0.1), spacing=0.025, position=(-0.05, 0.05, 0.05))
    scene.add_object(
        "floor",
        vertices=[[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]],
        faces=[[0, 2, 1], [0, 3, 2]],
    )
    return scene


def step_overhead(n: int, repeat: int) -> Dict[str, Any]:
    loop_us: List[float] = []
    engine_us: List[float] = []
    single_call_us: List[float] = []
    scene = tiny_scene()
    for _ in range(repeat):
        sim = scene.simulation()
        sim.step(100)  # warm up (contacts made, caches filled)
        w0 = sim.report()["wall_s"]
        step = sim.step
        t0 = time.perf_counter()
        for _ in range(n):
            step()
        t1 = time.perf_counter()
        w1 = sim.report()["wall_s"]
        loop_us.append((t1 - t0) / n * 1e6)
        engine_us.append((w1 - w0) / n * 1e6)
        t2 = time.perf_counter()
        sim.step(n)
        single_call_us.append((time.perf_counter() - t2) / n * 1e6)
    overhead = [a - b for a, b in zip(loop_us, engine_us)]
    return {
        "case": "step_overhead",
        "particles": scene.simulation().particle_count,
        "steps_per_run": n,
        "runs": repeat,
        "python_loop_us_per_step": statistics.median(loop_us),
        "engine_us_per_step": statistics.median(engine_us),
        "overhead_us_per_call": statistics.median(overhead),
        "overhead_us_all_runs": overhead,
        "step_n_single_call_us_per_step": statistics.median(single_call_us),
    }


def _burn(n: int) -> float:
    t = time.perf_counter()
    x = 0
    for i in range(n):
        x += i * i
    return time.perf_counter() - t


def free_cores(n: int = 5_000_000) -> float:
    """How many cores this machine gives us now: a pure-Python CPU loop run
    once, then in one process per core at the same time; the ratio of the
    work done per second (2.0 on an idle 2-core machine). The VM is shared
    with other builds, so the batch ratio is read against it."""
    import multiprocessing

    cores = os.cpu_count() or 1
    one = _burn(n)
    with multiprocessing.get_context("spawn").Pool(cores) as pool:
        pool.map(_burn, [1000] * cores)  # started
        t = time.perf_counter()
        pool.map(_burn, [n] * cores)
        many = time.perf_counter() - t
    return cores * one / many


def batch_speed(jobs: int, repeat: int) -> Dict[str, Any]:
    patterns = SHARED / "patterns" / "garmentcodedata"
    body = SHARED / "bodies" / "makehuman_female_young_body_10k.obj"
    samples = sorted(patterns.glob("*/*_specification.json"))[:jobs]
    options = dict(body=str(body), spacing=0.04, max_time=1.0)
    cores = os.cpu_count() or 1
    sequential: List[float] = []
    parallel: List[float] = []
    hashes: Dict[str, List[str]] = {}
    loads: List[float] = []
    free: List[float] = []
    for _ in range(repeat):
        free.append(free_cores())
        for label, workers, times in (("sequential", 1, sequential), ("parallel", cores, parallel)):
            loads.append(os.getloadavg()[0])
            out = Path(tempfile.mkdtemp(prefix=f"muslin-bench-{label}-"))
            t0 = time.perf_counter()
            rows = muslin.batch.run(
                [str(p) for p in samples], out, workers=workers, progress=False, **options
            )
            times.append(time.perf_counter() - t0)
            hashes.setdefault(label, []).append(",".join(str(r["state_hash"]) for r in rows))
            shutil.rmtree(out, ignore_errors=True)
    same = len(set(hashes["sequential"] + hashes["parallel"])) == 1
    return {
        "case": "batch",
        "jobs": len(samples),
        "cores": cores,
        "spacing_m": 0.04,
        "max_time_s": 1.0,
        "runs": repeat,
        "sequential_s": statistics.median(sequential),
        "parallel_s": statistics.median(parallel),
        "ratio": statistics.median(parallel) / statistics.median(sequential),
        "sequential_all_s": sequential,
        "parallel_all_s": parallel,
        "identical_results": same,
        # Other processes on the machine: the 1-minute load average before each run.
        "load_before_runs": loads,
        # Cores free for us, measured before each repeat (see free_cores).
        "free_cores": free,
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--json", help="write the results here")
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--batch", action="store_true", help="also time a batch of GarmentCodeData samples")
    p.add_argument("--batch-jobs", type=int, default=10)
    p.add_argument("--batch-repeat", type=int, default=3)
    a = p.parse_args()
    results: Dict[str, Any] = {
        "machine": f"{platform.node()} ({os.cpu_count()} cores, {platform.machine()})",
        "python": sys.version.split()[0],
        "muslin": muslin.__version__,
        "rows": [],
    }
    r = step_overhead(a.steps, a.repeat)
    results["rows"].append(r)
    print(
        f"step(): {r['particles']} particles, python loop {r['python_loop_us_per_step']:.2f} µs/step, "
        f"engine {r['engine_us_per_step']:.2f} µs/step, overhead {r['overhead_us_per_call']:.2f} µs/call "
        f"(median of {a.repeat}); step(N) in one call {r['step_n_single_call_us_per_step']:.2f} µs/step"
    )
    if a.batch:
        b = batch_speed(a.batch_jobs, a.batch_repeat)
        results["rows"].append(b)
        print(
            f"batch: {b['jobs']} jobs, one after another {b['sequential_s']:.1f} s, "
            f"{b['cores']} workers {b['parallel_s']:.1f} s, ratio {b['ratio']:.2f} "
            f"(median of {b['runs']}); identical results: {b['identical_results']}; "
            f"load average before the runs {min(b['load_before_runs']):.1f}–{max(b['load_before_runs']):.1f}, "
            f"free cores {min(b['free_cores']):.2f}–{max(b['free_cores']):.2f}"
        )
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
