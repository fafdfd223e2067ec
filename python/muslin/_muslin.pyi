"""Type stubs of the extension module (crates/muslin-py). SI units."""

import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "BlowUpError",
    "Fabric",
    "InputFormatError",
    "MuslinError",
    "OutputError",
    "Scene",
    "SceneError",
    "Simulation",
    "demo",
    "load_scene",
    "set_threads",
    "sew",
    "threads",
    "__version__",
]

__version__: str

_Path = Union[str, "os.PathLike[str]"]
_Vec3 = Sequence[float]
_Progress = Union[bool, None, Callable[[int, float, float], Any]]

class MuslinError(Exception):
    """Base class of every muslin error."""

class InputFormatError(MuslinError):
    """A mesh, pattern or other input file is missing or malformed."""

class SceneError(MuslinError):
    """A scene is invalid: a scene file's content, a piece, seam, object or fabric parameter."""

class BlowUpError(MuslinError):
    """The simulation blew up; `report` holds the run's report."""

    report: Dict[str, Any]

class OutputError(MuslinError):
    """An output could not be written."""

@final
class Fabric:
    def __new__(
        cls,
        *,
        base: str = "default",
        density: Optional[float] = None,
        thickness: Optional[float] = None,
        stretch_warp: Optional[float] = None,
        stretch_weft: Optional[float] = None,
        shear: Optional[float] = None,
        bending: Optional[float] = None,
        stretch_damping: Optional[float] = None,
        damping: Optional[float] = None,
        drag: Optional[float] = None,
        friction: Optional[float] = None,
        friction_kinetic: Optional[float] = None,
        friction_model: Optional[str] = None,
    ) -> Fabric: ...
    @staticmethod
    def from_dict(d: Dict[str, Any]) -> Fabric: ...
    def to_dict(self) -> Dict[str, Any]: ...
    @property
    def density(self) -> float:
        """Areal density [kg/m²]."""
    @property
    def thickness(self) -> float:
        """[m]"""
    @property
    def stretch_warp(self) -> float:
        """[N/m]"""
    @property
    def stretch_weft(self) -> float:
        """[N/m]"""
    @property
    def shear(self) -> float:
        """[N/m]"""
    @property
    def bending(self) -> float:
        """[N·m]"""
    @property
    def stretch_damping(self) -> float:
        """[N·s/m]"""
    @property
    def damping(self) -> float:
        """[1/s]"""
    @property
    def drag(self) -> float:
        """Dimensionless."""
    @property
    def friction(self) -> float: ...
    @property
    def friction_kinetic(self) -> float: ...
    @property
    def friction_model(self) -> str: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __ne__(self, value: object, /) -> bool: ...

@final
class Scene:
    def __new__(
        cls,
        *,
        name: str = "scene",
        fabric: Optional[Fabric] = None,
        solver: str = "leapfrog",
        dt: Optional[float] = None,
        gravity: Optional[_Vec3] = None,
        steps: Optional[int] = None,
        max_steps: int = ...,  # 10000
    ) -> Scene: ...
    name: str
    dt: Optional[float]
    """Step [s]; None while chosen automatically."""
    solver: str
    steps: Optional[int]
    max_steps: int
    settle: Tuple[float, float]
    """(kinetic energy per kg [J/kg], duration [s])."""
    fabric: Fabric
    @property
    def pieces(self) -> List[str]: ...
    @property
    def objects(self) -> List[str]: ...
    @property
    def seams(self) -> List[str]: ...
    def add_object(
        self,
        name: str,
        *,
        path: Optional[_Path] = None,
        vertices: Optional[npt.ArrayLike] = None,
        faces: Optional[npt.ArrayLike] = None,
        unit: str = "m",
        up: str = "y",
        position: _Vec3 = ...,  # (0, 0, 0)
        rotation: _Vec3 = ...,  # (0, 0, 0)
        scale: float = 1.0,
    ) -> None: ...
    def add_piece(
        self,
        name: str,
        contour: Optional[npt.ArrayLike] = None,
        *,
        rectangle: Optional[Tuple[float, float]] = None,
        holes: Optional[Sequence[npt.ArrayLike]] = None,
        spacing: float,
        position: _Vec3 = ...,  # (0, 0, 0)
        rotation: _Vec3 = ...,  # (-90, 0, 0): flat, face up
        pins: Optional[Sequence[Tuple[float, float]]] = None,
        grain_angle: float = 0.0,
    ) -> None: ...
    def add_pattern(self, path: _Path, *, spacing: float = 0.01) -> List[str]: ...
    def outline(self, piece: Union[str, int]) -> npt.NDArray[np.float64]: ...
    def add_seam(
        self,
        name: str,
        a: Tuple[Union[str, int], Sequence[int]],
        b: Tuple[Union[str, int], Sequence[int]],
    ) -> None: ...
    def simulation(self) -> Simulation: ...

@final
class Simulation:
    def __new__(cls, scene: Scene) -> Simulation: ...
    def step(self, n: int = 1) -> None: ...
    def run(
        self,
        *,
        until: Optional[str] = None,
        steps: Optional[int] = None,
        max_steps: Optional[int] = None,
        progress: _Progress = None,
    ) -> Dict[str, Any]: ...
    def record_frames(self, out: _Path, *, every: int) -> None: ...
    def export(self, out: _Path) -> List[str]: ...
    def report(self) -> Dict[str, Any]: ...
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """(n, 3) [m], read-only view."""
    @property
    def velocities(self) -> npt.NDArray[np.float64]:
        """(n, 3) [m/s], read-only view."""
    @property
    def contact_forces(self) -> npt.NDArray[np.float64]:
        """(n,) [N], read-only view."""
    @property
    def faces(self) -> npt.NDArray[np.uint32]:
        """(t, 3) particle indices, read-only view."""
    @property
    def masses(self) -> npt.NDArray[np.float64]:
        """(n,) [kg], read-only view."""
    @property
    def rest_positions(self) -> npt.NDArray[np.float64]:
        """(n, 2) [m] in the piece's plane."""
    @property
    def contacts(self) -> npt.NDArray[np.int64]:
        """(n, 2): (object, face) or (-1, -1)."""
    def face_strain(self) -> npt.NDArray[np.float64]: ...
    def set_positions(self, positions: npt.ArrayLike) -> None: ...
    def set_velocities(self, velocities: npt.ArrayLike) -> None: ...
    @property
    def steps(self) -> int: ...
    @property
    def time(self) -> float:
        """Simulated time [s]."""
    @property
    def dt(self) -> float:
        """Step [s]."""
    @property
    def solver(self) -> str: ...
    @property
    def particle_count(self) -> int: ...
    @property
    def pieces(self) -> List[Tuple[str, Tuple[int, int], Tuple[int, int]]]: ...
    @property
    def settled(self) -> bool: ...
    @property
    def kinetic_energy(self) -> float:
        """[J]"""
    def total_energy(self) -> float: ...
    def penetrations(self) -> int: ...
    def seams(self) -> List[Dict[str, Any]]: ...
    @property
    def blow_up(self) -> Optional[Dict[str, Any]]: ...
    @property
    def state_hash(self) -> str: ...

def load_scene(path: _Path) -> Scene: ...
def sew(
    pattern: _Path,
    *,
    body: _Path,
    unit: str = "m",
    up: str = "y",
    spacing: float = 0.01,
    dt: float = ...,  # 1/60
    max_time: float = 10.0,
    fabric: Optional[Fabric] = None,
) -> Scene: ...
def demo() -> Scene: ...
def set_threads(threads: int) -> int: ...
def threads() -> int: ...
