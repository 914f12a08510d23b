"""Volumetric bending of eqs. 33-39.

For each link the bending vectors V^s, V^t (eqs. 33-34) give the volume variation
vector u^A_AB = d^s (V^s . t^A) s^A - d^t (V^t . s^A) t^A (eq. 35, and eq. 36 for B);
eps^theta_A = (1 / V^theta_A) sum_links 1/2 S u^A_AB (eq. 37) and the potential is
1/2 Kv sum_A V^theta_A |eps^theta_A|^2 (eq. 38); its derivative is eq. 39.
Linearised, u_AB = d^s (dtheta . t) s - d^t (dtheta . s) t, the same for A and B.
"""

from __future__ import annotations

import numpy as np

from ..geometry import Assembly
from ..material import Material
from .base import Options, Strain, cell_strain, rotate, rotation_volumes

NAME = "volumetric_bending"


def strain(asm: Assembly, material: Material, options: Options) -> Strain:
    """Three rows per particle (the components of eps^theta_A), weights Kv V^theta_A."""
    ds = np.sqrt(asm.inertia_s / asm.areas)  # eq. 25
    dt = np.sqrt(asm.inertia_t / asm.areas)  # eq. 26
    s, t = asm.axis_s, asm.axis_t
    vtheta = rotation_volumes(asm, material, options)
    # d u_k / d theta_A = -d u_k / d dtheta, k = x, y, z: (3, M, 3), built in place
    # (0.23 s at 3M links, against 0.34-0.8 s for component-major storage)
    minus_g = np.empty((3, *s.shape))
    for k in range(3):
        np.multiply((dt * t[:, k])[:, None], s, out=minus_g[k])
        minus_g[k] -= (ds * s[:, k])[:, None] * t
    weights = [material.Kv * vtheta] * 3
    return cell_strain(NAME, asm, (None, minus_g, None, None), vtheta, weights, b_sign=(0, -1))


def energy(
    asm: Assembly, material: Material, options: Options, x: np.ndarray, rot: np.ndarray
) -> float:
    a, b = asm.links[:, 0], asm.links[:, 1]
    ds = np.sqrt(asm.inertia_s / asm.areas)
    dt = np.sqrt(asm.inertia_t / asm.areas)
    na, nb = rotate(rot, asm.normals, a), rotate(rot, asm.normals, b)
    sa, sb = rotate(rot, asm.axis_s, a), rotate(rot, asm.axis_s, b)
    ta, tb = rotate(rot, asm.axis_t, a), rotate(rot, asm.axis_t, b)
    vs = 0.5 * (np.cross(sa, sb) + np.cross(na, nb))  # eq. 33
    vt = 0.5 * (np.cross(ta, tb) + np.cross(na, nb))  # eq. 34

    def u(sx, tx):  # eqs. 35-36
        return (ds * np.einsum("ij,ij->i", vs, tx))[:, None] * sx - (
            dt * np.einsum("ij,ij->i", vt, sx)
        )[:, None] * tx

    half = 0.5 * asm.areas[:, None]
    n = asm.n_particles
    total = np.zeros((n, 3))
    for k in range(3):
        total[:, k] = np.bincount(a, half[:, 0] * u(sa, ta)[:, k], n) + np.bincount(
            b, half[:, 0] * u(sb, tb)[:, k], n
        )
    vtheta = rotation_volumes(asm, material, options)
    eps = total / vtheta[:, None]
    return 0.5 * material.Kv * float(np.sum(vtheta * np.sum(eps**2, axis=1)))
