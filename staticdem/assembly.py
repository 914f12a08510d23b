"""Global stiffness K = sum_e C_e^T W_e C_e and the particles' rigid-body modes."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import scipy.sparse as sp

from .effects import EFFECTS, Options, Strain
from .errors import SceneError
from .geometry import Assembly
from .material import Material

DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")


def strains(
    asm: Assembly, material: Material, effects: Iterable[str], options: Options
) -> list[Strain]:
    """The linearised strain operator of each named effect."""
    out = []
    for name in effects:
        if not isinstance(name, str) or name not in EFFECTS:
            raise SceneError(f"effects: unknown effect {name!r}; choose from {sorted(EFFECTS)}")
        out.append(EFFECTS[name].strain(asm, material, options))
    return out


def stiffness(
    asm: Assembly, material: Material, effects: Iterable[str], options: Options | None = None
) -> sp.csr_matrix:
    """The 6N x 6N stiffness of the listed effects, symmetric by construction."""
    options = options or Options()
    n = 6 * asm.n_particles
    k = sp.csr_matrix((n, n))
    for s in strains(asm, material, effects, options):
        k = k + s.stiffness()
    return k.tocsr()


def rigid_modes(positions: np.ndarray, center: np.ndarray | None = None) -> np.ndarray:
    """(6N, 6) rigid motions: three translations, then rotations about x, y, z.

    A rotation omega about ``center`` moves particle i by omega x (x_i - center) and
    turns it by omega.
    """
    x = np.asarray(positions, float)
    c = x.mean(axis=0) if center is None else np.asarray(center, float)
    r = x - c
    n = len(x)
    modes = np.zeros((n, 6, 6))
    modes[:, :3, :3] = np.eye(3)
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1.0
        modes[:, :3, 3 + k] = np.cross(e, r)
        modes[:, 3 + k, 3 + k] = 1.0
    return modes.reshape(6 * n, 6)


def curvature_modes(positions: np.ndarray, center: np.ndarray | None = None) -> np.ndarray:
    """(6N, 3) constant-curvature plate modes: w = x^2/2, x y, y^2/2 with Kirchhoff rotations.

    With rx = dw/dy and ry = -dw/dx these are the smoothest deformations of a plate's
    bending subsystem; AMG converges faster with them beside the rigid modes, because
    plate bending is fourth order and its low-energy modes include them.
    """
    x = np.asarray(positions, float)
    c = x.mean(axis=0) if center is None else np.asarray(center, float)
    px, py = (x[:, 0] - c[0]), (x[:, 1] - c[1])
    modes = np.zeros((len(x), 6, 3))
    for k, (w, dwdx, dwdy) in enumerate(
        ((px * px / 2, px, 0 * px), (px * py, py, px), (py * py / 2, 0 * px, py))
    ):
        modes[:, 2, k], modes[:, 3, k], modes[:, 4, k] = w, dwdy, -dwdx
    return modes.reshape(6 * len(x), 3)


def energy(
    asm: Assembly,
    material: Material,
    effects: Iterable[str],
    options: Options,
    positions: np.ndarray,
    rotations: np.ndarray,
) -> float:
    """Total nonlinear potential of the listed effects at a finite configuration."""
    return sum(EFFECTS[e].energy(asm, material, options, positions, rotations) for e in effects)
