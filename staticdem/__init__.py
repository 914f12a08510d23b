"""staticdem: quasi-static discrete element method on rigid Voronoi cells."""

from .errors import GeometryError, SceneError, SingularSystemError, SolverError, StaticDemError
from .geometry import Assembly, beam, block, plate
from .scene import Result, Scene, load_scene, run

__all__ = [
    "Assembly",
    "GeometryError",
    "Result",
    "Scene",
    "SceneError",
    "SingularSystemError",
    "SolverError",
    "StaticDemError",
    "beam",
    "block",
    "load_scene",
    "plate",
    "run",
]
__version__ = "0.1.0"
