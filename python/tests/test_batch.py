"""muslin.batch: 10 GarmentCodeData samples on the local engine and on a real
Dask cluster (scheduler and worker processes started here), identical
results; a batch killed mid-way and restarted redoes and loses nothing; a
failed job is recorded and the batch goes on.

Kept cheap: 4 cm spacing, 0.5 s simulated, the 10 000-face body."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Dict, Iterator, List

import pytest

import muslin
import muslin.batch
from conftest import BODY_10K

OPTIONS: Dict[str, Any] = dict(body=str(BODY_10K), spacing=0.04, max_time=0.5)
#: What must be equal between two runs of the same job (timings may differ).
SAME = ["name", "status", "error", "particles", "triangles", "steps", "settled", "penetrations",
        "fallen_particles", "max_strain", "seams", "seams_closed", "max_seam_gap_m", "open_seams", "state_hash"]


def results(out: Path) -> Dict[str, Dict[str, Any]]:
    found = {}
    for d in out.iterdir():
        if d.is_dir() and (d / "result.json").is_file():
            found[d.name] = json.loads((d / "result.json").read_text())
    return found


def summary(out: Path) -> List[Dict[str, str]]:
    with open(out / "summary.csv", newline="") as f:
        return list(csv.DictReader(f))


def key(rows: List[Dict[str, Any]]) -> List[List[str]]:
    return [[str(r[c]) for c in SAME] for r in rows]


@pytest.fixture(scope="module")
def local_run(tmp_path_factory: pytest.TempPathFactory, gcd_samples: List[Path]) -> Dict[str, Any]:
    out = tmp_path_factory.mktemp("local")
    t0 = time.perf_counter()
    rows = muslin.batch.run([str(p) for p in gcd_samples], out, workers=2, progress=False, **OPTIONS)
    return {"out": out, "rows": rows, "seconds": time.perf_counter() - t0}


def test_local_batch(local_run: Dict[str, Any], gcd_samples: List[Path]) -> None:
    out, rows = local_run["out"], local_run["rows"]
    names = [p.name[: -len("_specification.json")] for p in gcd_samples]
    assert [r["name"] for r in rows] == names
    assert all(r["status"] in ("ok", "blow_up") for r in rows), [(r["name"], r["error"]) for r in rows]
    assert sum(r["status"] == "ok" for r in rows) >= 8
    for r in rows:
        folder = out / r["name"]
        for f in ["cloth.obj", "cloth.ply", "object.obj", "report.json", "index.html", "preview.png"]:
            assert (folder / f).is_file(), (r["name"], f)
        report = json.loads((folder / "report.json").read_text())
        assert report["state_hash"] == r["state_hash"]
        assert r["seams"] == len(report["seams"]) > 0
        assert r["seams_closed"] == sum(s["closed"] for s in report["seams"])
        assert float(r["job_s"]) >= float(r["sim_wall_s"]) > 0
    # Both worker processes ran jobs, not this one.
    workers = {r["worker"] for r in rows}
    assert len(workers) == 2 and f":{os.getpid()}" not in " ".join(workers)
    table = summary(out)
    assert [t["name"] for t in table] == names
    assert table[0].keys() == set(muslin.batch.SUMMARY_COLUMNS)
    assert not list(out.glob(".tmp-*"))


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A real Dask cluster on localhost: `dask scheduler` and `dask worker`
    (2 processes, 1 thread each) as subprocesses."""
    d = tmp_path_factory.mktemp("dask")
    file = d / "scheduler.json"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    common = ["--no-dashboard"]
    scheduler = subprocess.Popen(
        [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
         "--scheduler-file", str(file), *common],
        stdout=subprocess.DEVNULL, stderr=open(d / "scheduler.log", "w"), env=env,
        start_new_session=True,
    )
    worker = subprocess.Popen(
        [sys.executable, "-m", "dask", "worker", "--scheduler-file", str(file), "--nworkers", "2",
         "--nthreads", "1", "--host", "127.0.0.1", *common],
        stdout=subprocess.DEVNULL, stderr=open(d / "worker.log", "w"), env=env,
        start_new_session=True,
    )
    try:
        deadline = time.time() + 60
        while not file.exists():
            assert time.time() < deadline, (d / "scheduler.log").read_text()
            time.sleep(0.2)
        address = json.loads(file.read_text())["address"]
        from distributed import Client

        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for p in (worker, scheduler):
            os.killpg(p.pid, signal.SIGTERM)
        for p in (worker, scheduler):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def test_dask_batch_gives_identical_results(
    dask_cluster: str, local_run: Dict[str, Any], gcd_samples: List[Path], tmp_path: Path
) -> None:
    rows = muslin.batch.run(
        [str(p) for p in gcd_samples], tmp_path, address=dask_cluster, progress=False, **OPTIONS
    )
    assert key(rows) == key(local_run["rows"])
    # Ran on the cluster's two worker processes, none of the local ones.
    workers = {r["worker"] for r in rows}
    assert len(workers) == 2 and not workers & {r["worker"] for r in local_run["rows"]}
    assert key([dict(r) for r in summary(tmp_path)]) == key(local_run["rows"])
    for r in rows:
        a = (tmp_path / r["name"] / "cloth.obj").read_bytes()
        b = (local_run["out"] / r["name"] / "cloth.obj").read_bytes()
        assert a == b, r["name"]


def test_killed_batch_resumes_without_redoing_or_losing(
    tmp_path: Path, local_run: Dict[str, Any], gcd_samples: List[Path]
) -> None:
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "muslin.batch", *[str(p) for p in gcd_samples], "--out", str(out),
           "--body", str(BODY_10K), "--spacing", "0.04", "--max-time", "0.5", "--quiet"]
    p = subprocess.Popen(cmd + ["--workers", "1"], start_new_session=True,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while (len(results(out)) if out.exists() else 0) < 3:
        assert p.poll() is None, p.stderr.read() if p.stderr else ""
        assert time.time() < deadline
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    before = results(out)
    assert 3 <= len(before) < 10
    # Nothing half-written passes for a result: every job folder is complete.
    for d in out.iterdir():
        if d.is_dir() and not d.name.startswith(".tmp-"):
            assert (d / "result.json").is_file() and (d / "report.json").is_file(), d
    p = subprocess.run(cmd + ["--workers", "2"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    after = results(out)
    assert len(after) == 10
    for name, r in before.items():
        assert after[name]["run_id"] == r["run_id"], f"{name} was redone"
    assert not list(out.glob(".tmp-*"))
    rows = summary(out)
    assert key([dict(r) for r in rows]) == key(local_run["rows"])
    # A third run has nothing to do.
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and results(out) == after


def test_failed_job_is_recorded_and_the_batch_goes_on(tmp_path: Path, gcd_samples: List[Path]) -> None:
    bad = tmp_path / "broken_specification.json"
    bad.write_text('{"pattern": {"panels": 3}}')
    out = tmp_path / "out"
    jobs = [str(bad), str(gcd_samples[0])]
    rows = muslin.batch.run(jobs, out, workers=1, progress=False, **OPTIONS)
    assert [r["status"] for r in rows] == ["failed", "ok"]
    with pytest.raises(muslin.InputFormatError) as e:
        muslin.sew(bad, body=BODY_10K)
    assert rows[0]["error"] == f"InputFormatError: {e.value}"
    first = results(out)
    # Rerun: both done, neither rerun; with retry_failed the failure is retried.
    muslin.batch.run(jobs, out, workers=1, progress=False, **OPTIONS)
    assert results(out) == first
    muslin.batch.run(jobs, out, workers=1, progress=False, retry_failed=True, **OPTIONS)
    again = results(out)
    assert again["broken"]["run_id"] != first["broken"]["run_id"]
    assert again[rows[1]["name"]]["run_id"] == first[rows[1]["name"]]["run_id"]


def test_jobs_from_folders_dicts_and_names(tmp_path: Path, gcd_samples: List[Path]) -> None:
    folder = gcd_samples[0].parent.parent
    jobs = muslin.batch.jobs_from(folder, body="b.obj", spacing=0.05)
    assert len(jobs) == len(list(folder.glob("*/*_specification.json")))
    assert all(j.kind == "pattern" and j.body == "b.obj" and j.spacing == 0.05 for j in jobs)
    scene = tmp_path / "s.toml"
    scene.write_text("")
    jobs = muslin.batch.jobs_from(
        [scene, {"pattern": str(gcd_samples[0]), "fabric": {"density": 0.2}}, str(gcd_samples[0])],
        body="b.obj",
    )
    assert [j.name for j in jobs] == ["s", gcd_samples[0].name[:-19], gcd_samples[0].name[:-19] + "_2"]
    assert jobs[0].kind == "scene" and jobs[0].body is None
    with pytest.raises(ValueError, match="needs a `body`"):
        muslin.batch.jobs_from([str(gcd_samples[0])])
