"""staticdem: quasi-static discrete element method on rigid Voronoi cells."""

from .errors import GeometryError, SceneError, SingularSystemError, SolverError, StaticDemError
from .geometry import Assembly, beam, block, plate

__all__ = [
    "Assembly",
    "GeometryError",
    "SceneError",
    "SingularSystemError",
    "SolverError",
    "StaticDemError",
    "beam",
    "block",
    "plate",
]
__version__ = "0.1.0"
