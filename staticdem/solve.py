"""Static solves of K u = f with held DOFs: sparse direct, or AMG-preconditioned CG.

Before any factorisation, the supports are checked against the rigid motions of
every connected group of particles: a group that the supports leave free to move
rigidly makes K singular, and the error names those motions.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl
from scipy.sparse.csgraph import connected_components

from .assembly import rigid_modes
from .errors import SceneError, SingularSystemError, SolverError
from .geometry import Assembly
from .supports import Constraints

SOLVERS = ("direct", "amg")
REFINEMENT_STEPS = 5
MOTION_NAMES = (
    "translation x",
    "translation y",
    "translation z",
    "rotation about x",
    "rotation about y",
    "rotation about z",
)


@dataclass(frozen=True)
class SolverSettings:
    """Which solver, and how tightly. ``tol`` bounds the relative residual."""

    method: str = "direct"
    tol: float = 1e-8
    maxiter: int = 2000

    def __post_init__(self) -> None:
        if self.method not in SOLVERS:
            raise SceneError(f"solver.method: expected one of {SOLVERS}, got {self.method!r}")
        if not (isinstance(self.tol, float | int) and 0 < self.tol < 1):
            raise SceneError(f"solver.tol: must be in (0, 1), got {self.tol!r}")
        if not (isinstance(self.maxiter, int) and self.maxiter > 0):
            raise SceneError(f"solver.maxiter: must be a positive integer, got {self.maxiter!r}")


@dataclass(frozen=True)
class Solution:
    """Displacements and rotations (6N,), with how the solve went."""

    u: np.ndarray
    residual: float
    method: str
    iterations: int
    seconds: float
    convergence_factor: float | None = None
    residual_floor: float = 0.0


def free_rigid_motions(asm: Assembly, held: Constraints) -> list[str]:
    """Rigid motions that the supports leave free, per connected group of particles.

    A group's rigid modes restricted to its held DOFs must have full rank (6); each
    missing rank is a free motion, named by the mode it is closest to.
    """
    n = asm.n_particles
    graph = sp.csr_matrix((np.ones(asm.n_links), (asm.links[:, 0], asm.links[:, 1])), shape=(n, n))
    n_groups, label = connected_components(graph, directed=False)
    mask = held.mask.reshape(n, 6)
    free = []
    for g in range(n_groups):
        members = np.flatnonzero(label == g)
        modes = rigid_modes(asm.positions[members]).reshape(len(members), 6, 6)
        rows = modes[mask[members]]  # (held DOFs of the group, 6)
        if len(rows):
            scaled = rows / np.maximum(np.abs(rows).max(axis=0), 1e-300)
            # the 6 x 6 Gram matrix has the same null space, at no cost in the row count
            ev, vec = np.linalg.eigh(scaled.T @ scaled)
            null = vec[:, ev <= 1e-12 * max(ev.max(), 1.0)].T
        else:
            null = np.eye(6)
        for v in null:
            where = (
                f"group of {len(members)} particle(s) around particle {members[0]}"
                if n_groups > 1
                else "the assembly"
            )
            free.append(f"{MOTION_NAMES[int(np.argmax(np.abs(v)))]} of {where}")
    return free


def check_supports(asm: Assembly, held: Constraints) -> None:
    """Raise SingularSystemError naming the free rigid motions, if there are any."""
    free = free_rigid_motions(asm, held)
    if free:
        shown = "; ".join(free[:6]) + (f"; and {len(free) - 6} more" if len(free) > 6 else "")
        raise SingularSystemError(
            f"supports: too few to hold the assembly, free rigid motions: {shown}"
        )


def solve(
    K: sp.csr_matrix,
    f: np.ndarray,
    held: Constraints,
    settings: SolverSettings,
    positions: np.ndarray,
) -> Solution:
    """Solve K u = f for the free DOFs, with u = held.values on the held ones.

    Raises
    ------
    SolverError
        If the relative residual ||K_ff u_f - b|| / ||b|| exceeds ``settings.tol``.
    """
    start = time.perf_counter()
    free = ~held.mask
    u = held.values.copy()
    b = f[free] - K[free][:, held.mask] @ held.values[held.mask]
    kff = K[free][:, free].tocsr()
    zero_diag = np.flatnonzero(kff.diagonal() <= 0)
    if zero_diag.size:
        dof = np.flatnonzero(free)[zero_diag[0]]
        raise SingularSystemError(
            f"effects: DOF {('ux', 'uy', 'uz', 'rx', 'ry', 'rz')[dof % 6]} of particle {dof // 6} "
            "has no stiffness; the listed effects leave it free (add bending or shear)"
        )
    norm_b = float(np.linalg.norm(b))
    if norm_b == 0.0:
        return Solution(u, 0.0, settings.method, 0, time.perf_counter() - start)
    if settings.method == "direct":
        x, iters, factor = _direct(kff, b, settings.tol), 1, None
    else:
        x, iters, factor = _amg(kff, b, settings, positions, free)
    if not np.all(np.isfinite(x)):
        raise SolverError(
            f"solver.{settings.method}: the solution is not finite (K is singular or near it)"
        )
    residual = float(np.linalg.norm(kff @ x - b)) / norm_b
    floor = residual_floor(kff, x, norm_b)
    if residual > max(settings.tol, floor):
        raise SolverError(
            f"solver.{settings.method}: relative residual {residual:.3g} is above solver.tol = "
            f"{settings.tol:g} (and above the rounding floor {floor:.2g})"
        )
    u[free] = x
    return Solution(u, residual, settings.method, iters, time.perf_counter() - start, factor, floor)


def residual_floor(kff: sp.csr_matrix, x: np.ndarray, norm_b: float) -> float:
    """eps || |K| |x| || / ||b||: the relative residual of x rounded to doubles.

    No double-precision vector has a smaller residual than the rounding of K x
    itself, so a residual at this floor is a solve at working precision. The floor
    grows with the particle count and with D/h; it passes 1e-8 near 30 000 particles
    of the thinnest Table 1 plate.
    """
    return float(np.finfo(float).eps * np.linalg.norm(abs(kff) @ np.abs(x)) / norm_b)


def _direct(kff: sp.csr_matrix, b: np.ndarray, tol: float) -> np.ndarray:
    # K is symmetric positive definite: a symmetric ordering without pivoting is an
    # LDL^T in effect, with a third of the fill of the default column ordering
    try:
        lu = spl.splu(
            kff.tocsc(),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
    except RuntimeError as exc:
        raise SingularSystemError(f"solver.direct: K is singular ({exc})") from None
    x = lu.solve(b)
    norm_b = np.linalg.norm(b)
    # iterative refinement recovers the digits that thin plates and nu near 0.5 cost
    for _ in range(REFINEMENT_STEPS):
        r = b - kff @ x
        if np.linalg.norm(r) <= 0.1 * tol * norm_b:
            break
        x = x + lu.solve(r)
    return x


def _amg(kff, b, settings, positions, free):
    import pyamg

    # symmetric Jacobi scaling: translations and rotations differ by a length squared
    d = 1.0 / np.sqrt(kff.diagonal())
    a = (sp.diags(d) @ kff @ sp.diags(d)).tocsr()
    modes = rigid_modes(positions)[free] / d[:, None]
    ml = pyamg.smoothed_aggregation_solver(a, B=modes, symmetry="symmetric", max_coarse=500)
    residuals: list[float] = []
    y = ml.solve(
        d * b, tol=settings.tol * 0.5, accel="cg", maxiter=settings.maxiter, residuals=residuals
    )
    iters = max(len(residuals) - 1, 0)
    factor = (residuals[-1] / residuals[0]) ** (1.0 / iters) if iters and residuals[0] > 0 else None
    return d * y, iters, factor
