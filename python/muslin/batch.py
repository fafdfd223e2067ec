"""Batches of muslin runs: one result folder per job and a summary table.

A job is a scene file, or a sewing pattern on a body with a fabric (as
``muslin sew``). :func:`run` runs a list or a folder of jobs

* locally, in parallel, in worker processes (the default: one per core, one
  engine thread each), or
* on an existing Dask cluster when given its scheduler ``address``
  (``dask scheduler`` and ``dask worker`` processes; every worker needs
  ``muslin`` installed and the job files and output folder at the same
  paths, e.g. a shared file system).

It is resumable: a job whose folder ``OUT/<name>/`` holds ``result.json``
is done and skipped. Each job is written into a temporary folder
``OUT/.tmp-<name>-<id>/`` and renamed to ``OUT/<name>/`` when complete, so
a killed batch loses no finished result and leaves no half-written one. A
job that fails (bad input, blow-up, a worker error) is recorded in its
folder's ``result.json`` with its error, and the batch goes on; rerun with
``retry_failed=True`` to try the failed ones again.

``OUT/summary.csv`` has a row per job (see :data:`SUMMARY_COLUMNS`): status,
error, particles, steps, settled, penetrations, seam closure, strain,
timings [s], state hash. It is rewritten (atomically) after every job.

From the command line::

    python -m muslin.batch ../shared/assets/patterns/garmentcodedata \\
        --body ../shared/assets/bodies/mean_all.obj --out gcd [--address tcp://host:8786]
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import shutil
import socket
import sys
import time
import uuid
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

__all__ = ["Job", "SUMMARY_COLUMNS", "jobs_from", "run", "run_job", "main"]

#: Files taken as sewing patterns in a folder (as ``muslin sew DIR``).
PATTERN_SUFFIXES = ("_specification.json", ".svg", ".dxf")

#: Columns of ``summary.csv``, in order.
SUMMARY_COLUMNS = [
    "name",
    "status",  # ok | blow_up | failed
    "error",
    "kind",  # scene | pattern
    "source",
    "body",
    "particles",
    "triangles",
    "steps",
    "simulated_time_s",
    "settled",
    "penetrations",
    "fallen_particles",  # below every object at the end: slid off or missed
    "max_strain",
    "seams",
    "seams_closed",
    "max_seam_gap_m",
    "open_seams",
    "state_hash",
    "build_s",
    "sim_wall_s",
    "export_s",
    "job_s",
    "worker",
    "run_id",
    "finished_at",
    "out",
]

RESULT = "result.json"
SUMMARY = "summary.csv"
TMP_PREFIX = ".tmp-"


@dataclass(frozen=True)
class Job:
    """One run. Either ``scene`` (a scene file, TOML), or ``pattern`` (a
    GarmentCode ``*_specification.json``, SVG or DXF-AAMA file) sewn onto
    ``body`` (a mesh in ``unit``, ``up`` its up axis) at ``spacing`` [m]
    with the implicit solver's ``dt`` [s] for at most ``max_time`` [s]
    simulated, until settled. ``fabric``: None (the job kind's default),
    ``"default"``, ``"sewing"``, or a dict of :class:`muslin.Fabric` fields
    (``Fabric.to_dict()`` keys). ``steps``: scene jobs only, exactly this
    many steps instead of the scene's plan."""

    name: str
    scene: Optional[str] = None
    pattern: Optional[str] = None
    body: Optional[str] = None
    fabric: Union[None, str, Dict[str, Any]] = None
    unit: str = "m"
    up: str = "y"
    spacing: float = 0.01
    dt: float = 1.0 / 60.0
    max_time: float = 10.0
    steps: Optional[int] = None

    @property
    def kind(self) -> str:
        return "scene" if self.scene is not None else "pattern"


def _stem(path: Path) -> str:
    name = path.name
    for suffix in (".toml",) + PATTERN_SUFFIXES:
        if name.lower().endswith(suffix):
            return name[: -len(suffix)]
    return path.stem


def _is_pattern(path: Path) -> bool:
    return path.name.lower().endswith(PATTERN_SUFFIXES)


def _folder(folder: Path) -> List[Path]:
    found = sorted(
        p
        for p in folder.rglob("*")
        if p.is_file() and (p.suffix.lower() == ".toml" or _is_pattern(p))
    )
    if not found:
        raise ValueError(
            f"{folder}: no scenes (*.toml) or patterns "
            "(*_specification.json, .svg, .dxf) in this folder"
        )
    return found


JobSource = Union[str, "os.PathLike[str]", Job, Mapping[str, Any]]


def jobs_from(
    source: Union[str, "os.PathLike[str]", Iterable[JobSource]],
    **defaults: Any,
) -> List[Job]:
    """Jobs from a folder (every ``*.toml`` scene and every pattern under it,
    recursively, sorted by path), or from a list of folders, paths,
    :class:`Job` s and dicts of Job fields. ``defaults`` (``body``,
    ``fabric``, ``unit``, ``up``, ``spacing``, ``dt``, ``max_time``,
    ``steps``) apply to every job that does not set them (``body`` to
    pattern jobs only). Names come from the file names (a pattern's without
    ``_specification``); repeated names get ``_2``, ``_3``…"""
    fields = set(Job.__dataclass_fields__)
    unknown = set(defaults) - fields
    if unknown:
        raise TypeError(f"unknown job options: {', '.join(sorted(unknown))}")
    items: List[Any] = (
        [source] if isinstance(source, (str, os.PathLike)) else list(source)
    )
    expanded: List[Any] = []
    for item in items:
        if isinstance(item, (str, os.PathLike)) and Path(item).is_dir():
            expanded.extend(_folder(Path(item)))
        else:
            expanded.append(item)
    jobs: List[Job] = []
    for item in expanded:
        if isinstance(item, Job):
            jobs.append(item)
            continue
        if isinstance(item, Mapping):
            data = dict(item)
        else:
            path = Path(item)
            key = "scene" if path.suffix.lower() == ".toml" else "pattern"
            data = {key: str(path)}
        bad = set(data) - fields
        if bad:
            raise TypeError(f"unknown job fields: {', '.join(sorted(bad))}")
        merged = {k: v for k, v in defaults.items() if k not in data}
        if data.get("scene") is not None:
            merged.pop("body", None)
        merged.update(data)
        for key in ("scene", "pattern", "body"):
            if merged.get(key) is not None:
                merged[key] = str(merged[key])
        if "name" not in merged:
            path_of = merged.get("scene") or merged.get("pattern")
            if path_of is None:
                raise ValueError(f"job {data!r}: give `scene` or `pattern`")
            merged["name"] = _stem(Path(path_of))
        jobs.append(Job(**merged))
    seen: Dict[str, int] = {}
    named: List[Job] = []
    for job in jobs:
        if (job.scene is None) == (job.pattern is None):
            raise ValueError(f"job '{job.name}': give either `scene` or `pattern`")
        if job.pattern is not None and job.body is None:
            raise ValueError(f"job '{job.name}': a pattern job needs a `body`")
        if not job.name or "/" in job.name or job.name.startswith("."):
            raise ValueError(f"job name {job.name!r}: expected a plain folder name")
        k = seen.get(job.name, 0) + 1
        seen[job.name] = k
        named.append(job if k == 1 else replace(job, name=f"{job.name}_{k}"))
    return named


# ---------------------------------------------------------------------------
# One job (runs on a worker)
# ---------------------------------------------------------------------------


def _fabric(spec: Union[None, str, Mapping[str, Any]]) -> Any:
    import muslin

    if spec is None:
        return None
    if isinstance(spec, str):
        return muslin.Fabric(base=spec)
    return muslin.Fabric.from_dict(dict(spec))


def _build(job: Job) -> Any:
    import muslin

    fabric = _fabric(job.fabric)
    if job.scene is not None:
        scene = muslin.load_scene(job.scene)
        if fabric is not None:
            scene.fabric = fabric
        if job.steps is not None:
            scene.steps = job.steps
        return scene
    assert job.pattern is not None and job.body is not None
    return muslin.sew(
        job.pattern,
        body=job.body,
        unit=job.unit,
        up=job.up,
        spacing=job.spacing,
        dt=job.dt,
        max_time=job.max_time,
        fabric=fabric,
    )


def _row(job: Job, report: Optional[Mapping[str, Any]]) -> Dict[str, Any]:
    row: Dict[str, Any] = {c: "" for c in SUMMARY_COLUMNS}
    row.update(
        name=job.name,
        kind=job.kind,
        source=job.scene if job.scene is not None else job.pattern,
        body=job.body or "",
    )
    if report is not None:
        seams = report.get("seams") or []
        row.update(
            particles=report["particles"],
            triangles=report["triangles"],
            steps=report["steps"],
            simulated_time_s=report["simulated_time_s"],
            settled=report["settled"],
            penetrations=report["penetrations"],
            fallen_particles=report["fallen_particles"],
            max_strain=report["max_strain"],
            seams=len(seams),
            seams_closed=sum(1 for s in seams if s["closed"]),
            max_seam_gap_m=max((s["gap_m"] for s in seams), default=0.0),
            open_seams=";".join(s["name"] for s in seams if not s["closed"]),
            state_hash=report["state_hash"],
            sim_wall_s=report["wall_s"],
        )
    return row


def _write_json(path: Path, data: Any) -> None:
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=2)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


OLD_PREFIX = TMP_PREFIX + "old-"


def _publish(tmp: Path, final: Path) -> None:
    """Renames the complete folder `tmp` to `final`. An older result there
    is moved aside first (``.tmp-old-<id>-<name>``) and deleted once the
    new one is in place; a batch killed in between gets it back
    (:func:`_clean_temporaries`)."""
    if final.exists():
        old = final.with_name(f"{OLD_PREFIX}{uuid.uuid4().hex[:12]}-{final.name}")
        os.rename(final, old)
        os.rename(tmp, final)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.rename(tmp, final)


def _clean_temporaries(out: Path) -> None:
    """Removes the temporary folders of a killed batch (never complete,
    never results), after putting back an older result moved aside whose
    replacement never arrived."""
    for stale in sorted(out.glob(f"{TMP_PREFIX}*")):
        if not stale.is_dir():
            continue
        if stale.name.startswith(OLD_PREFIX):
            name = stale.name[len(OLD_PREFIX) + 13 :]
            if name and not (out / name).exists():
                os.rename(stale, out / name)
                continue
        shutil.rmtree(stale, ignore_errors=True)


def run_job(
    job: Union[Job, Mapping[str, Any]], out: str, threads: int = 1, retry_failed: bool = False
) -> Dict[str, Any]:
    """Runs one job into ``out/<name>/`` (written as a temporary folder and
    renamed when complete) and returns its summary row; a job whose folder
    already holds a result is not run again (unless it failed and
    ``retry_failed``). Never raises for a failure of
    the job itself: the row's ``status`` is ``failed`` or ``blow_up`` and
    ``error`` says why. ``threads``: engine threads for this process (the
    first job a process runs sets them)."""
    import muslin

    if not isinstance(job, Job):
        job = Job(**dict(job))
    muslin.set_threads(max(1, int(threads)))
    out_dir = Path(out)
    final = out_dir / job.name
    if (final / RESULT).is_file():
        with open(final / RESULT, encoding="utf-8") as f:
            done: Dict[str, Any] = json.load(f)
        if not (retry_failed and done.get("status") == "failed"):
            return done
    run_id = uuid.uuid4().hex
    tmp = out_dir / f"{TMP_PREFIX}{job.name}-{run_id[:12]}"
    tmp.mkdir(parents=True)
    t0 = time.perf_counter()
    status, error, report, sim = "ok", "", None, None
    build_s = export_s = 0.0
    try:
        scene = _build(job)
        sim = scene.simulation()
        build_s = time.perf_counter() - t0
        try:
            report = sim.run()
        except muslin.BlowUpError as e:
            status, error, report = "blow_up", str(e), e.report
        t1 = time.perf_counter()
        sim.export(str(tmp))
        export_s = time.perf_counter() - t1
    except muslin.MuslinError as e:
        status, error = "failed", f"{type(e).__name__}: {e}"
    except Exception as e:  # a bug: recorded, the batch goes on
        status, error = "failed", f"internal error: {type(e).__name__}: {e}"
    if sim is not None and report is None:
        report = sim.report()
    row = _row(job, report)
    row.update(
        status=status,
        error=error,
        build_s=round(build_s, 6),
        export_s=round(export_s, 6),
        job_s=round(time.perf_counter() - t0, 6),
        worker=f"{socket.gethostname()}:{os.getpid()}",
        run_id=run_id,
        finished_at=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        out=job.name,
    )
    _write_json(tmp / RESULT, {**row, "job": asdict(job), "report": report})
    _publish(tmp, final)
    return row


# ---------------------------------------------------------------------------
# The batch
# ---------------------------------------------------------------------------


def _read_result(out: Path, job: Job) -> Optional[Dict[str, Any]]:
    path = out / job.name / RESULT
    if not path.is_file():
        return None
    with open(path, encoding="utf-8") as f:
        data: Dict[str, Any] = json.load(f)
    return {c: data.get(c, "") for c in SUMMARY_COLUMNS}


def _write_summary(out: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=SUMMARY_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows({c: r.get(c, "") for c in SUMMARY_COLUMNS} for r in rows)
    tmp = out / f"{SUMMARY}.{os.getpid()}.tmp"
    tmp.write_text(text.getvalue(), encoding="utf-8")
    os.replace(tmp, out / SUMMARY)


class _Summary:
    """The rows of the batch's jobs, in job order, kept in memory and
    written to summary.csv at most every few seconds while jobs finish
    (and at the end), so a long batch does not rewrite it per job."""

    EVERY_S = 5.0

    def __init__(self, out: Path, jobs: Sequence[Job], bar: Any) -> None:
        self.out, self.jobs, self.bar = out, jobs, bar
        self.rows: Dict[str, Dict[str, Any]] = {}
        for job in jobs:
            row = _read_result(out, job)
            if row is not None:
                self.rows[job.name] = row
        self.written = 0.0

    def finished(self, job: Job) -> None:
        row = _read_result(self.out, job)
        if row is not None:
            self.rows[job.name] = row
        if self.bar is not None:
            self.bar.update(1)
        if time.monotonic() - self.written >= self.EVERY_S:
            self.write()

    def ordered(self) -> List[Dict[str, Any]]:
        return [self.rows[j.name] for j in self.jobs if j.name in self.rows]

    def write(self) -> List[Dict[str, Any]]:
        rows = self.ordered()
        _write_summary(self.out, rows)
        self.written = time.monotonic()
        return rows


def _failure_row(job: Job, error: str) -> Dict[str, Any]:
    row = _row(job, None)
    row.update(status="failed", error=error, out=job.name)
    return row


def _record_failure(out: Path, job: Job, error: str) -> None:
    """A job whose worker failed outside `run_job` (a lost worker): its
    failure is recorded as its result."""
    tmp = out / f"{TMP_PREFIX}{job.name}-{uuid.uuid4().hex[:12]}"
    tmp.mkdir(parents=True)
    row = _failure_row(job, error)
    _write_json(tmp / RESULT, {**row, "job": asdict(job), "report": None})
    _publish(tmp, out / job.name)


def _progress(total: int, initial: int, enabled: bool) -> Any:
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="job", desc="muslin batch")


def run(
    jobs: Union[str, "os.PathLike[str]", Iterable[JobSource]],
    out: Union[str, "os.PathLike[str]"],
    *,
    address: Optional[str] = None,
    workers: Optional[int] = None,
    threads_per_job: Optional[int] = None,
    retry_failed: bool = False,
    progress: bool = True,
    **job_defaults: Any,
) -> List[Dict[str, Any]]:
    """Runs ``jobs`` (a folder, or a list: see :func:`jobs_from`, which
    ``job_defaults`` such as ``body=``, ``spacing=`` go to) into ``out``
    and returns the summary rows (also in ``out/summary.csv``), in job
    order.

    ``address``: a Dask scheduler (``"tcp://host:8786"``) to run on; None
    runs locally in ``workers`` processes (default: one per core;
    ``workers=1`` runs in this process). ``threads_per_job``: engine
    threads per job (default: cores / workers locally, 1 on a cluster).
    Jobs already done in ``out`` are skipped (failed ones too unless
    ``retry_failed``). ``progress``: a progress bar (tqdm) on stderr."""
    job_list = jobs_from(jobs, **job_defaults)
    out_dir = Path(out).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    _clean_temporaries(out_dir)
    summary = _Summary(out_dir, job_list, None)
    pending = [
        job
        for job in job_list
        if job.name not in summary.rows
        or (retry_failed and summary.rows[job.name]["status"] == "failed")
    ]
    summary.bar = _progress(len(job_list), len(job_list) - len(pending), progress)
    try:
        if pending:
            if address is not None:
                _run_dask(pending, out_dir, address, threads_per_job or 1, retry_failed, summary)
            else:
                cores = os.cpu_count() or 1
                n = max(1, min(workers or cores, len(pending)))
                threads = threads_per_job or max(1, cores // n)
                _run_local(pending, out_dir, n, threads, retry_failed, summary)
    finally:
        if summary.bar is not None:
            summary.bar.close()
        summary.write()
    return summary.ordered()


def _run_local(
    pending: Sequence[Job],
    out: Path,
    workers: int,
    threads: int,
    retry: bool,
    summary: _Summary,
) -> None:
    if workers == 1:
        for job in pending:
            run_job(job, str(out), threads, retry)
            summary.finished(job)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    # spawn: a fresh interpreter per worker (no fork of a running engine).
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = {
            pool.submit(run_job, asdict(job), str(out), threads, retry): job for job in pending
        }
        for future in as_completed(futures):
            job = futures[future]
            try:
                future.result()
            except BrokenProcessPool as e:
                # Which job took the worker down is unknown: stop, keep what
                # is finished, let a rerun resume.
                raise RuntimeError(
                    "muslin.batch: a worker process died (a crash, or this script starts the "
                    "batch without `if __name__ == \"__main__\":` — workers are spawned and "
                    "import the main module); finished jobs are kept, run again to resume "
                    "(workers=1 runs in this process)"
                ) from e
            except Exception as e:  # the job could not be sent or returned
                _record_failure(out, job, f"worker failed: {type(e).__name__}: {e}")
            summary.finished(job)


def _run_dask(
    pending: Sequence[Job],
    out: Path,
    address: str,
    threads: int,
    retry: bool,
    summary: _Summary,
) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "muslin.batch with an address needs Dask: pip install 'dask[distributed]'"
        ) from e
    with Client(address, timeout="30s") as client:
        futures = {
            client.submit(
                run_job,
                asdict(job),
                str(out),
                threads,
                retry,
                key=f"muslin-{job.name}-{uuid.uuid4().hex[:8]}",
                pure=False,
            ): job
            for job in pending
        }
        for future in as_completed(list(futures)):
            job = futures[future]
            try:
                future.result()
            except Exception as e:  # the task failed on every try (lost workers)
                _record_failure(out, job, f"worker failed: {type(e).__name__}: {e}")
            summary.finished(job)


# ---------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m muslin.batch SOURCE... --out DIR``: see :func:`run`."""
    p = argparse.ArgumentParser(
        prog="python -m muslin.batch",
        description="Run muslin jobs (scene files, or patterns on a body) into one folder each, "
        "with OUT/summary.csv; resumable.",
    )
    p.add_argument("source", nargs="+", help="folders, scene files (.toml) or pattern files")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--body", help="body mesh for pattern jobs")
    p.add_argument("--unit", default="m", help="the body's unit: mm, cm, m, in")
    p.add_argument("--up", default="y", help="the body's up axis: x y z -x -y -z")
    p.add_argument("--spacing", type=float, default=0.01, help="particle spacing [m]")
    p.add_argument("--dt", type=float, default=1.0 / 60.0, help="step of the implicit solver [s]")
    p.add_argument("--max-time", type=float, default=10.0, help="simulated time at most [s]")
    p.add_argument("--fabric", help='"default", "sewing", or a JSON object of Fabric fields')
    p.add_argument("--address", help="Dask scheduler address (default: run locally)")
    p.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    p.add_argument("--threads-per-job", type=int, help="engine threads per job")
    p.add_argument("--retry-failed", action="store_true", help="run failed jobs again")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    fabric: Union[None, str, Dict[str, Any]] = a.fabric
    if a.fabric and a.fabric.lstrip().startswith("{"):
        fabric = json.loads(a.fabric)
    defaults: Dict[str, Any] = dict(
        unit=a.unit, up=a.up, spacing=a.spacing, dt=a.dt, max_time=a.max_time, fabric=fabric
    )
    if a.body:
        defaults["body"] = a.body
    import muslin

    try:
        rows = run(
            a.source,
            a.out,
            address=a.address,
            workers=a.workers,
            threads_per_job=a.threads_per_job,
            retry_failed=a.retry_failed,
            progress=not a.quiet,
            **defaults,
        )
    except (ValueError, TypeError, muslin.MuslinError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    failed = [r for r in rows if r["status"] != "ok"]
    if not a.quiet:
        print(
            f"{len(rows)} jobs, {len(failed)} not ok; summary in {Path(a.out) / SUMMARY}",
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
