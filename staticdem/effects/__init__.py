"""The link potentials of the paper, one module each.

Each module has ``NAME``, ``strain(asm, material, options) -> Strain`` (the sparse
strain operator and weights of its linearisation) and ``energy(asm, material,
options, positions, rotations)`` (its nonlinear potential at finite rotations).
"""

from types import ModuleType

from . import bending, normal, shear, volumetric, volumetric_bending
from .base import Options, Strain

#: Every effect, by scene name, in the order the paper introduces them.
EFFECTS: dict[str, ModuleType] = {
    m.NAME: m for m in (normal, volumetric, shear, bending, volumetric_bending)
}

__all__ = ["EFFECTS", "Options", "Strain"]
