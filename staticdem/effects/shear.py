"""Shear springs of eqs. 19-22, with the shear-locking reduction of eq. 49.

The relative displacement at the lever point P (eq. 19) is
delta = (x_B + rot_B BP^0) - (x_A + rot_A AP^0); its part across n is the shear.
Potential per link: 1/2 sum_{e in s, t} Ks*_e S/D_eq (delta . e)^2, whose gradient
is the force of eq. 20 and the torques of eqs. 21-22. Linearised:
delta = u_B - u_A + theta_B x (P - B) - theta_A x (P - A).
"""

from __future__ import annotations

import numpy as np

from ..geometry import Assembly
from ..material import Material
from .base import (
    Options,
    Strain,
    cross,
    lever_point,
    link_strain,
    link_vectors,
    rotate,
    shear_reduction,
)

NAME = "shear"


def stiffness_factors(asm: Assembly, options: Options) -> np.ndarray:
    """(M, 2) factor Ks*/Ks of the shear along s and t (eq. 49 where D_eq/h >= 2.5)."""
    if not options.locking_reduction:
        return np.ones((asm.n_links, 2))
    return shear_reduction((asm.distances / asm.shear_thickness.T).T)


def strain(asm: Assembly, material: Material, options: Options) -> Strain:
    """Two rows per link (delta . s, delta . t), weights Ks* S / D_eq.

    About the midpoint of AB, P - B = -(P - A): both rotations enter with the same
    coefficient -(P - A) x e, stored once.
    """
    p = lever_point(asm, options)
    midpoint = options.lever == "midpoint"
    axes = link_vectors(asm.axis_s, asm.axis_t)
    turn_a = cross(p - asm.positions[asm.links[:, 0]], axes)
    # negated in place: these are among the largest arrays of an assembly
    np.negative(turn_a, out=turn_a)
    turn_b = None if midpoint else cross(p - asm.positions[asm.links[:, 1]], axes)
    blocks = (np.negative(axes), turn_a, None, turn_b)
    k = material.Ks * asm.areas / asm.distances
    factor = stiffness_factors(asm, options)
    weights = [k * factor[:, 0], k * factor[:, 1]]
    return link_strain(NAME, asm, blocks, weights, b_sign=(-1, 1 if midpoint else 0))


def energy(
    asm: Assembly, material: Material, options: Options, x: np.ndarray, rot: np.ndarray
) -> float:
    a, b = asm.links[:, 0], asm.links[:, 1]
    p = lever_point(asm, options)
    delta = (x[b] + rotate(rot, p - asm.positions[b], b)) - (
        x[a] + rotate(rot, p - asm.positions[a], a)
    )
    k = material.Ks * asm.areas / asm.distances
    factor = stiffness_factors(asm, options)
    total = 0.0
    for col, e in enumerate((asm.axis_s, asm.axis_t)):
        # the face's axis carried by the mean rotation of the two particles
        e_now = 0.5 * (rotate(rot, e, a) + rotate(rot, e, b))
        e_now /= np.linalg.norm(e_now, axis=1, keepdims=True)
        total += float(np.sum(k * factor[:, col] * np.einsum("ij,ij->i", delta, e_now) ** 2))
    return 0.5 * total
