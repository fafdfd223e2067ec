"""The Python API: round trips, numpy views, the CLI's files and messages."""

from __future__ import annotations

import gc
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import muslin
from conftest import BODY_10K, GCD, ROOT, asset

SCENE = """
name = "ball"
[simulation]
dt = 0.0016666666666666668
steps = 60
[fabric]
density = 0.15
[[object]]
builtin = "sphere"
radius = 0.2
faces = 800
[[piece]]
name = "sheet"
rectangle = [0.6, 0.6]
spacing = 0.05
position = [-0.3, 0.25, 0.3]
"""


def write_scene(tmp_path: Path, text: str = SCENE) -> Path:
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


def square_on_floor(**kw: object) -> muslin.Scene:
    scene = muslin.Scene(name="square", **kw)  # type: ignore[arg-type]
    scene.add_piece("sq", rectangle=(0.3, 0.3), spacing=0.03, position=(-0.15, 0.1, 0.15))
    scene.add_object(
        "floor",
        vertices=np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], dtype=float),
        faces=np.array([[0, 2, 1], [0, 3, 2]]),
    )
    return scene


# -- round trips ------------------------------------------------------------


def test_fabric_round_trip() -> None:
    f = muslin.Fabric(density=0.2, stretch_warp=30.0, friction=0.3, friction_kinetic=0.2)
    assert f.density == 0.2 and f.stretch_warp == 30.0
    assert (f.friction, f.friction_kinetic, f.friction_model) == (0.3, 0.2, "coulomb")
    d = f.to_dict()
    assert d["friction"] == {"mode": "coulomb", "static_coefficient": 0.3, "kinetic_coefficient": 0.2}
    assert muslin.Fabric.from_dict(d) == f
    sewing = muslin.Fabric(base="sewing")
    assert sewing.density == pytest.approx(0.187)
    assert muslin.Fabric.from_dict({"density": 0.3}).stretch_warp == muslin.Fabric().stretch_warp


def test_scene_properties_round_trip() -> None:
    scene = square_on_floor(solver="implicit", dt=0.01, steps=5)
    assert (scene.solver, scene.dt, scene.steps) == ("implicit", 0.01, 5)
    scene.steps = None
    scene.max_steps = 123
    assert (scene.steps, scene.max_steps) == (None, 123)
    scene.fabric = muslin.Fabric(density=0.25)
    assert scene.fabric.density == 0.25
    scene.settle = (1e-3, 0.1)
    assert scene.settle == (1e-3, 0.1)
    assert scene.pieces == ["sq"] and scene.objects == ["floor"]
    scene.dt = None
    assert scene.dt is None
    sim = scene.simulation()
    assert sim.dt == 0.01  # the implicit solver's default step for scenes without dt


def test_scene_file_run_and_export_match_the_cli(tmp_path: Path, cli: Path) -> None:
    path = write_scene(tmp_path)
    scene = muslin.load_scene(path)
    assert scene.name == "ball" and scene.steps == 60
    sim = scene.simulation()
    report = sim.run()
    assert report["steps"] == 60 and sim.steps == 60
    assert report["state_hash"] == sim.state_hash
    out = tmp_path / "py"
    files = sim.export(out)
    assert files == ["cloth.obj", "cloth.ply", "object.obj", "report.json"]
    cli_out = tmp_path / "cli"
    subprocess.run([str(cli), "--quiet", "run", str(path), "--out", str(cli_out)], check=True)
    for name in ["cloth.obj", "cloth.ply", "object.obj", "index.html", "preview.png", "report.json"]:
        assert (out / name).is_file(), name
        assert (cli_out / name).is_file(), name
    # The same simulation, the same bits: identical meshes.
    for name in ["cloth.obj", "cloth.ply", "object.obj"]:
        assert (out / name).read_bytes() == (cli_out / name).read_bytes(), name
    ours, theirs = (json.loads((d / "report.json").read_text()) for d in (out, cli_out))
    assert set(ours) == set(theirs)
    timing = {"wall_s", "stages", "linear_solve", "threads"}
    assert {k: v for k, v in ours.items() if k not in timing} == {
        k: v for k, v in theirs.items() if k not in timing
    }
    # report() is report.json without `outputs`.
    mine = sim.report()
    assert set(mine) == set(ours) - {"outputs"}


def test_run_plans(tmp_path: Path) -> None:
    sim = square_on_floor().simulation()
    sim.step()
    sim.step(9)
    assert sim.steps == 10 and sim.time == pytest.approx(10 * sim.dt)
    r = sim.run(steps=5)
    assert r["steps"] == 15
    r = sim.run(until="settled", max_steps=20000)
    assert r["settled"] and sim.settled
    with pytest.raises(ValueError):
        sim.run(until="settled", steps=3)
    with pytest.raises(ValueError):
        sim.run(until="forever")


def test_progress_callback_and_bar(capsys: pytest.CaptureFixture[str]) -> None:
    sim = square_on_floor().simulation()
    calls: list[tuple[int, float, float]] = []
    sim.run(steps=300, progress=lambda done, t, ke: calls.append((done, t, ke)))
    assert calls and calls[-1][0] == 300 and calls[-1][1] == pytest.approx(sim.time)
    sim.run(steps=50, progress=True)
    assert "50/50" in capsys.readouterr().err


# -- numpy views --------------------------------------------------------------


def test_views_reflect_the_state_without_copying() -> None:
    sim = square_on_floor().simulation()
    x, v, f = sim.positions, sim.velocities, sim.contact_forces
    n = sim.particle_count
    assert x.shape == (n, 3) and x.dtype == np.float64 and v.shape == (n, 3) and f.shape == (n,)
    assert not x.flags.writeable and not x.flags.owndata
    assert x.base is sim
    start = x.copy()
    sim.step(20)
    # The same array shows the new state: it is the engine's memory.
    assert not np.array_equal(x, start)
    assert np.shares_memory(x, sim.positions)
    assert np.array_equal(x, sim.positions)
    assert (x[:, 1] < start[:, 1]).all()  # falling
    assert (v[:, 1] < 0).all() and np.array_equal(v, sim.velocities)
    sim.step(200)
    with pytest.raises(ValueError):
        x[0, 0] = 1.0  # read-only
    # Contacts with the floor, and the forces of those contacts.
    c = sim.contacts
    assert c.shape == (n, 2) and c.dtype == np.int64
    touching = c[:, 0] >= 0
    assert touching.any() and (c[touching, 0] == 0).all()
    assert (f[touching] > 0).any() and (f[~touching] == 0).all()
    faces = sim.faces
    assert faces.dtype == np.uint32 and faces.shape[1] == 3 and faces.max() < n
    assert sim.masses.sum() == pytest.approx(0.3 * 0.3 * 0.15)  # area × density [kg]
    strain = sim.face_strain()
    assert strain.shape == (faces.shape[0],)
    assert strain.max() == pytest.approx(sim.report()["max_strain"], rel=0.5)


def test_a_view_keeps_its_simulation_alive() -> None:
    sim = square_on_floor().simulation()
    sim.step(50)
    x = sim.positions
    expected = x.copy()
    del sim
    gc.collect()
    assert np.array_equal(x, expected)


def test_views_stay_valid_through_implicit_split_steps() -> None:
    # The implicit solver redoes large steps as halves from a copy of the
    # state: the buffers must be reused, not replaced.
    scene = square_on_floor(solver="implicit", dt=1 / 30)
    sim = scene.simulation()
    x = sim.positions
    address = x.__array_interface__["data"][0]
    # Velocities that tear the sheet apart in one step force splits.
    rng = np.random.default_rng(1)
    sim.set_velocities(rng.uniform(-5.0, 5.0, size=(sim.particle_count, 3)))
    report = sim.run(steps=10)
    assert report["linear_solve"]["split_steps"] > 0
    assert sim.positions.__array_interface__["data"][0] == address
    assert np.array_equal(x, sim.positions)


def test_set_positions_and_velocities() -> None:
    sim = square_on_floor().simulation()
    x = sim.positions
    moved = x + np.array([0.0, 0.5, 0.0])
    sim.set_positions(moved)
    assert np.array_equal(x, moved)
    sim.set_velocities(np.zeros_like(moved) + [0.0, 1.0, 0.0])
    assert (sim.velocities[:, 1] == 1.0).all()
    with pytest.raises(ValueError, match=r"expected shape \(\d+, 3\)"):
        sim.set_positions(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="finite"):
        sim.set_positions(np.full_like(moved, np.nan))


# -- building scenes in code --------------------------------------------------


def test_scene_from_arrays_contours_and_seams() -> None:
    scene = muslin.Scene(name="tube", gravity=(0.0, 0.0, 0.0), solver="implicit", dt=1 / 60)
    w, h = 0.3, 0.2
    contour = np.array([[0, 0], [w, 0], [w, h], [0, h]])
    # Two panels facing each other, 10 cm apart, sewn along both long sides.
    scene.add_piece("front", contour, spacing=0.02, position=(0, 0, 0.05), rotation=(0, 0, 0))
    scene.add_piece("back", contour, spacing=0.02, position=(0, 0, -0.05), rotation=(0, 0, 0))
    ring = scene.outline("front")
    assert ring.shape[1] == 2 and (ring[:4] == [[0, 0], [0.02, 0], [0.04, 0], [0.06, 0]]).all()
    bottom = [i for i, (u, v) in enumerate(ring) if v == 0]
    top = [i for i, (u, v) in enumerate(ring) if v == h]
    top = sorted(top, key=lambda i: ring[i][0])
    scene.add_seam("bottom", ("front", bottom), (1, bottom))
    scene.add_seam("top", ("front", top), ("back", top))
    assert scene.seams == ["bottom", "top"]
    sim = scene.simulation()
    report = sim.run(steps=180)
    seams = {s["name"]: s for s in report["seams"]}
    assert seams["bottom"]["closed"] and seams["top"]["closed"], seams
    assert seams["bottom"]["length_m"] == pytest.approx(w)
    assert sim.seams() == report["seams"]


def test_pattern_pieces_in_a_scene_and_sew() -> None:
    spec = sorted(GCD.glob("*/*_specification.json"))[0]
    scene = muslin.Scene(name="garment", fabric=muslin.Fabric(base="sewing"), solver="implicit", dt=1 / 60)
    names = scene.add_pattern(spec, spacing=0.05)
    assert names and scene.pieces == names and scene.seams
    scene.add_object("body", path=BODY_10K)
    sewn = muslin.sew(spec, body=BODY_10K, spacing=0.05, max_time=0.2)
    assert sewn.pieces == names and sewn.seams == scene.seams and sewn.objects == ["makehuman_female_young_body_10k"]
    assert sewn.solver == "implicit" and sewn.max_steps == 12
    sim = sewn.simulation()
    r = sim.run()
    assert r["steps"] == 12 and len(r["seams"]) == len(sewn.seams)
    assert "makehuman_female_young_body_10k" in r["imports"]


def test_demo_scene() -> None:
    scene = muslin.demo()
    assert scene.name == "demo" and scene.objects == ["dress_form"]


# -- errors: one class per kind, the CLI's messages ---------------------------


def cli_error(cli: Path, *args: str) -> tuple[int, str]:
    p = subprocess.run([str(cli), *args], capture_output=True, text=True)
    lines = [line for line in p.stderr.splitlines() if line.startswith("error: ")]
    assert lines, p.stderr
    return p.returncode, lines[-1][len("error: ") :]


def test_input_format_error_has_the_cli_message(tmp_path: Path, cli: Path) -> None:
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0\nf 1 2 3\n")
    code, message = cli_error(cli, "drop", str(bad), "--out", str(tmp_path / "o"))
    assert code == 2
    scene = muslin.Scene()
    with pytest.raises(muslin.InputFormatError) as e:
        scene.add_object("bad", path=bad)
    assert str(e.value) == message
    assert isinstance(e.value, muslin.MuslinError)
    pattern = tmp_path / "x_specification.json"
    pattern.write_text("{ not json")
    code, message = cli_error(cli, "sew", str(pattern), "--body", str(BODY_10K), "--out", str(tmp_path / "s"))
    with pytest.raises(muslin.InputFormatError) as e:
        muslin.sew(pattern, body=BODY_10K)
    assert str(e.value) == message


def test_scene_error_has_the_cli_message(tmp_path: Path, cli: Path) -> None:
    path = write_scene(tmp_path, SCENE.replace("spacing = 0.05", "spacin = 0.05"))
    code, message = cli_error(cli, "run", str(path), "--out", str(tmp_path / "o"))
    assert code == 2
    with pytest.raises(muslin.SceneError) as e:
        muslin.load_scene(path)
    assert str(e.value) == message
    assert "scene.toml:" in message
    # A mesh named by the scene file is an input-format error.
    (tmp_path / "m.obj").write_text("v 0 0 0\nf 1 2 3\n")
    text = SCENE.replace('builtin = "sphere"\nradius = 0.2\nfaces = 800', 'file = "m.obj"')
    path = write_scene(tmp_path, text)
    code, message = cli_error(cli, "run", str(path), "--out", str(tmp_path / "o"))
    with pytest.raises(muslin.InputFormatError) as e:
        muslin.load_scene(path)
    assert str(e.value) == message
    # Scenes built in code: the scene file's words.
    with pytest.raises(muslin.SceneError, match="fabric.density must be a positive number, got -1"):
        muslin.Fabric(density=-1.0)
    with pytest.raises(muslin.SceneError, match='simulation.solver: expected "leapfrog" or "implicit"'):
        muslin.Scene(solver="rk4")
    scene = muslin.Scene()
    with pytest.raises(muslin.SceneError, match="face 0 names vertex 7"):
        scene.add_object("o", vertices=np.zeros((3, 3)), faces=[[0, 1, 7]])
    with pytest.raises(muslin.SceneError, match="the scene has no fabric pieces"):
        scene.simulation()
    with pytest.raises(muslin.SceneError, match="piece 'p': contour: "):
        scene.add_piece("p", [[0, 0], [1, 1], [1, 0], [0, 1]], spacing=0.1)  # crosses itself
    with pytest.raises(muslin.SceneError, match="piece 'q': spacing must be a positive length"):
        scene.add_piece("q", rectangle=(0.1, 0.1), spacing=0.0)


def test_blow_up_error(tmp_path: Path, cli: Path) -> None:
    text = SCENE.replace("dt = 0.0016666666666666668", "dt = 0.05").replace(
        "density = 0.15", "density = 0.15\nstretch_warp = 5000.0\nstretch_weft = 5000.0"
    )
    path = write_scene(tmp_path, text)
    code, message = cli_error(cli, "run", str(path), "--out", str(tmp_path / "o"))
    assert code == 3
    sim = muslin.load_scene(path).simulation()
    with pytest.raises(muslin.BlowUpError) as e:
        sim.run()
    # The CLI adds where the outputs went.
    assert message.startswith(str(e.value) + "; the outputs in")
    assert e.value.report["blow_up"]["step"] == sim.blow_up["step"]  # type: ignore[index]
    assert np.isfinite(sim.positions).all()  # the last good state
    with pytest.raises(muslin.BlowUpError):
        sim.step()
    assert "report.json" in sim.export(tmp_path / "after")


def test_output_error(tmp_path: Path) -> None:
    sim = square_on_floor().simulation()
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(muslin.MuslinError, match="cannot create the output folder"):
        sim.export(blocker / "out")


# -- frames ---------------------------------------------------------------------


def test_record_frames(tmp_path: Path) -> None:
    sim = square_on_floor().simulation()
    sim.record_frames(tmp_path, every=10)
    sim.step(30)
    files = sim.export(tmp_path)
    assert files[:4] == ["cloth.obj", "cloth.ply", "object.obj", "frames/frame_000010.ply"]
    index = json.loads((tmp_path / "frames" / "index.json").read_text())
    assert [f["step"] for f in index["frames"]] == [10, 20, 30]


# -- stubs ----------------------------------------------------------------------


def test_stubs_match_the_module() -> None:
    p = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "muslin._muslin"],
        capture_output=True,
        text=True,
        cwd=ROOT.parent,  # not the source tree: check the installed package
    )
    assert p.returncode == 0, p.stdout + p.stderr


def test_package_type_checks_against_its_stubs() -> None:
    p = subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(ROOT / "pyproject.toml"), str(ROOT / "python" / "muslin")],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert p.returncode == 0, p.stdout + p.stderr


def test_py_typed_is_installed() -> None:
    assert (Path(muslin.__file__).parent / "py.typed").is_file()
    assert (Path(muslin.__file__).parent / "_muslin.pyi").is_file()


def test_assets() -> None:
    asset("bodies/makehuman_female_young_body_10k.obj")


def test_ctrl_c_stops_a_run(tmp_path: Path) -> None:
    script = tmp_path / "long.py"
    script.write_text(
        "import sys, muslin\n"
        "s = muslin.Scene(dt=1/600)\n"
        "s.add_piece('sq', rectangle=(0.2, 0.2), spacing=0.05, position=(0, 1, 0))\n"
        "sim = s.simulation()\n"
        "print('started', flush=True)\n"
        "try:\n"
        "    sim.run(steps=10**9)\n"
        "except KeyboardInterrupt:\n"
        "    print('stopped', sim.steps, sim.report()['steps'], flush=True)\n"
    )
    import signal
    import time

    p = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True, cwd=tmp_path)
    assert p.stdout is not None
    assert p.stdout.readline().strip() == "started"
    time.sleep(0.5)
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=30)
    words = out.split()
    assert words[0] == "stopped" and 0 < int(words[1]) < 10**9 and words[1] == words[2]
