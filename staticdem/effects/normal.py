"""Normal spring: the Ks part of eq. 15.

Potential per link: 1/2 Ks S/D_eq (D^n)^2 with D^n = D_eq - |AB| (eq. 3).
Linearised: D^n = -(u_B - u_A) . n.
"""

from __future__ import annotations

import numpy as np

from ..geometry import Assembly
from ..material import Material
from .base import Options, Strain, link_strain

NAME = "normal"


def strain(asm: Assembly, material: Material, options: Options) -> Strain:
    """Rows (u_B - u_A) . n, weights Ks S / D_eq."""
    n = asm.normals[None]
    weights = [material.Ks * asm.areas / asm.distances]
    return link_strain(NAME, asm, (-n, None, None, None), weights, b_sign=(-1, 0))


def energy(
    asm: Assembly, material: Material, options: Options, x: np.ndarray, rot: np.ndarray
) -> float:
    """The nonlinear potential at positions ``x`` (N, 3) and rotations ``rot`` (N, 3, 3)."""
    a, b = asm.links[:, 0], asm.links[:, 1]
    dn = asm.distances - np.linalg.norm(x[b] - x[a], axis=1)
    return 0.5 * float(np.sum(material.Ks * asm.areas / asm.distances * dn**2))
