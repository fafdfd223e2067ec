"""muslin: cloth and garment simulation (Python bindings of the Rust engine).

Units are SI throughout: metres, kilograms, seconds (angles in degrees
where scene files take degrees). See docs/python.md.

    import muslin
    scene = muslin.load_scene("scene.toml")          # or muslin.sew(...), muslin.Scene(...)
    sim = scene.simulation()
    sim.step(10)
    report = sim.run(until="settled", progress=True)
    sim.positions                                     # (n, 3) float64 view [m], no copy
    sim.export("out")                                 # the files `muslin run` writes

Batches of jobs, locally or on a Dask cluster: :mod:`muslin.batch`.
"""

from muslin._muslin import (
    BlowUpError,
    Fabric,
    InputFormatError,
    MuslinError,
    OutputError,
    Scene,
    SceneError,
    Simulation,
    __version__,
    demo,
    load_scene,
    set_threads,
    sew,
    threads,
)

__all__ = [
    "BlowUpError",
    "Fabric",
    "InputFormatError",
    "MuslinError",
    "OutputError",
    "Scene",
    "SceneError",
    "Simulation",
    "__version__",
    "demo",
    "load_scene",
    "set_threads",
    "sew",
    "threads",
]
