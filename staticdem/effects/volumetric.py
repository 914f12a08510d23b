"""Volumetric term of eq. 15, from the particle volume strains of eq. 13.

Potential: 1/2 Kv sum_A V^theta_A (eps^v_A)^2 with
eps^v_A = (1 / V^theta_A) sum_links 1/2 S D^n (eq. 13, V^theta = V c_A of eq. 18).
Its derivative with respect to D^n_AB is Kv S (eps_A + eps_B) / 2 = Kv S eps_AB,
which is the volumetric force of eq. 15 with eq. 14.
"""

from __future__ import annotations

import numpy as np

from ..geometry import Assembly
from ..material import Material
from .base import Options, Strain, cell_strain, incidence, rotation_volumes

NAME = "volumetric"


def strain(asm: Assembly, material: Material, options: Options) -> Strain:
    """One row per particle: eps^v_A, weight Kv V^theta_A."""
    n = asm.normals[None]
    vtheta = rotation_volumes(asm, material, options)
    # D^n = -(u_B - u_A) . n
    weights = [material.Kv * vtheta]
    return cell_strain(NAME, asm, (n, None, None, None), vtheta, weights, b_sign=(-1, 0))


def energy(
    asm: Assembly, material: Material, options: Options, x: np.ndarray, rot: np.ndarray
) -> float:
    a, b = asm.links[:, 0], asm.links[:, 1]
    dn = asm.distances - np.linalg.norm(x[b] - x[a], axis=1)
    vtheta = rotation_volumes(asm, material, options)
    eps = incidence(asm) @ (0.5 * asm.areas * dn) / vtheta
    return 0.5 * material.Kv * float(np.sum(vtheta * eps**2))
