"""Internal forces and torques at finite rotations, from the effects' nonlinear potentials.

Each effect of :mod:`staticdem.effects` has a nonlinear potential E(x, rot) written
with the particles' positions x and rotation matrices rot
(``effects.<name>.energy``). :class:`ForceModel` evaluates the same potentials and
their analytic gradients, vectorised over links:

- the force on particle A is ``F_A = -dE/dx_A``;
- the torque on A is ``T_A = -dE/dphi_A``, the derivative with respect to a spatial
  infinitesimal rotation ``rot_A -> exp([dphi_A]x) rot_A``. A vector carried by A,
  ``v = rot_A v0``, then moves by ``dv = dphi_A x v``, so that
  ``dE/dphi_A = sum_v v x dE/dv`` over every vector v that A carries.

The derivations, effect by effect, are in ``docs/dynamics.md``. Displacements enter
as ``x = X + u``; link vectors are formed as ``D n + (u_B - u_A)`` and rotated frames
as ``(rot - I) v0`` where it matters, so that a displacement of 1e-7 of the spacing
keeps its digits.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from ..effects import EFFECTS, Options
from ..effects.base import lever_point, rotation_volumes
from ..effects.bending import torsion_constant
from ..effects.shear import stiffness_factors
from ..errors import SceneError
from ..geometry import Assembly
from ..material import Material
from .kernels import vdot


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise dot product of (3, M) component-major vectors."""
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Cross product of (3, M) component-major vectors."""
    out = np.empty_like(u)
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        np.multiply(u[j], v[k], out=out[i])
        out[i] -= u[k] * v[j]
    return out


@dataclass
class ForceResult:
    """Potential energy, and the (N, 3) forces and torques on the particles."""

    energy: float
    force: np.ndarray
    torque: np.ndarray
    parts: dict[str, float] = field(default_factory=dict)

    @property
    def generalised(self) -> np.ndarray:
        """(6N,) vector (F_x, F_y, F_z, T_x, T_y, T_z per particle): minus the gradient."""
        return np.column_stack([self.force, self.torque]).ravel()


class _Kinematics:
    """Per-link quantities at one configuration, shared by the effects.

    Vectors are component-major, (3, M): every arithmetic operation then runs over
    contiguous rows.
    """

    def __init__(self, model: ForceModel, ut: np.ndarray, rt: np.ndarray):
        """ut (3, N) displacements, rt (3, 3, N) rotations, component-major."""
        self.model = model
        self.du = ut[:, model.b] - ut[:, model.a]
        # n^A, s^A, t^A (eq. 27) as (3 vectors, 3 components, M)
        self.fa = self._frame(rt[:, :, model.a], model.basis_t)
        self.fb = self._frame(rt[:, :, model.b], model.basis_t)
        self._stretch = None
        self._relative = None
        # coefficients of d(st, tn, ns)/d phi_A in the torques, summed over the effects
        self.coef = np.zeros((3, len(model.d)))

    @staticmethod
    def _frame(r: np.ndarray, basis_t: np.ndarray) -> np.ndarray:
        """out[k, i] = sum_j r[i, j] basis_t[j, k]: each link's rotation of its frame."""
        out = np.empty((3, 3, r.shape[2]))
        for k in range(3):
            for i in range(3):
                o = out[k, i]
                np.multiply(r[i, 0], basis_t[0, k], out=o)
                o += r[i, 1] * basis_t[1, k]
                o += r[i, 2] * basis_t[2, k]
        return out

    @property
    def relative(self):
        """st, tn, ns of eqs. 29-31: the relative rotation of A and B, measured on the face."""
        if self._relative is None:
            (na, sa, ta), (nb, sb, tb) = self.fa, self.fb
            self._relative = (
                0.5 * (_dot(sa, tb) - _dot(sb, ta)),
                0.5 * (_dot(ta, nb) - _dot(tb, na)),
                0.5 * (_dot(na, sb) - _dot(nb, sa)),
            )
        return self._relative

    def relative_torque(self) -> np.ndarray:
        """sum_k coef_k d(st, tn, ns)_k/d phi_A, as (3, M); d/d phi_B is its opposite.

        d st/d phi_A = (s^A x t^B - t^A x s^B)/2, d tn/d phi_A = (t^A x n^B - n^A x t^B)/2,
        d ns/d phi_A = (n^A x s^B - s^A x n^B)/2.
        """
        (na, sa, ta), (nb, sb, tb) = self.fa, self.fb
        c = 0.5 * self.coef
        return (
            c[0] * (_cross(sa, tb) - _cross(ta, sb))
            + c[1] * (_cross(ta, nb) - _cross(na, tb))
            + c[2] * (_cross(na, sb) - _cross(sa, nb))
        )

    @property
    def stretch(self):
        """(|AB| - D, unit AB) with |AB| - D formed without cancellation."""
        if self._stretch is None:
            m = self.model
            ab = m.dn + self.du
            length = np.sqrt(_dot(ab, ab))
            dl = (2.0 * m.d * _dot(m.n, self.du) + _dot(self.du, self.du)) / (length + m.d)
            self._stretch = (dl, ab / length)
        return self._stretch


class ForceModel:
    """The nonlinear potentials of the listed effects, with their forces and torques.

    Parameters
    ----------
    asm, material, effects, options
        As for :func:`staticdem.assembly.stiffness`.

    ``evaluate(u, rot)`` takes displacements u (N, 3) of the particle reference points
    (the Voronoi generators) and rotation matrices rot (N, 3, 3); it returns the total
    potential and the forces and torques on every particle, torques about its
    generator.
    """

    def __init__(
        self,
        asm: Assembly,
        material: Material,
        effects: Iterable[str],
        options: Options | None = None,
    ):
        self.asm, self.material = asm, material
        self.options = options or Options()
        self.effects = tuple(effects)
        for name in self.effects:
            if name not in EFFECTS:
                raise SceneError(f"effects: unknown effect {name!r}; choose from {sorted(EFFECTS)}")
        self.a, self.b = asm.links[:, 0], asm.links[:, 1]
        self.n = np.ascontiguousarray(asm.normals.T)
        self.d = asm.distances
        self.dn = self.d * self.n  # X_B - X_A
        # reference frame (n, s, t): (3 vectors, 3 components, M)
        self.basis = np.stack([asm.normals, asm.axis_s, asm.axis_t], axis=2)  # (M, 3, 3) columns
        self.basis_t = np.ascontiguousarray(self.basis.transpose(1, 2, 0))  # [j, k, m]
        self.ends = np.concatenate([self.a, self.b])  # the particle of each [A | B] link term
        opts, mat = self.options, material
        self.vtheta = rotation_volumes(asm, mat, opts)
        self.k_normal = mat.Ks * asm.areas / asm.distances
        # shear: stiffness per axis and the lever arms P - X in the (n, s, t) basis
        self.k_shear = (
            (mat.Ks * asm.areas / asm.distances)[:, None] * stiffness_factors(asm, opts)
        ).T
        p = lever_point(asm, opts)
        self.lever_a = np.ascontiguousarray(
            np.einsum("mi,mij->jm", p - asm.positions[self.a], self.basis)
        )
        self.lever_b = np.ascontiguousarray(
            np.einsum("mi,mij->jm", p - asm.positions[self.b], self.basis)
        )
        self.lever_on_n = not (np.any(self.lever_a[1:]) or np.any(self.lever_b[1:]))
        # bending: J, I^t, I^s with Ks / D (eq. 28)
        k = mat.Ks / asm.distances
        self.k_bend = (k * torsion_constant(asm, opts), k * asm.inertia_t, k * asm.inertia_s)
        self.ds = np.sqrt(asm.inertia_s / asm.areas)  # eq. 25
        self.dt = np.sqrt(asm.inertia_t / asm.areas)  # eq. 26
        self.half_s = 0.5 * asm.areas

    def _gather(self, values: np.ndarray) -> np.ndarray:
        """sum over links of the (k, 2M) terms [on A | on B], per particle: (k, N)."""
        n = self.asm.n_particles
        return np.stack([np.bincount(self.ends, row, n) for row in values])

    # ------------------------------------------------------------ evaluation

    def evaluate(self, u: np.ndarray, rot: np.ndarray, parts: bool = False) -> ForceResult:
        """Energy, forces and torques at displacements u (N, 3) and rotations rot (N, 3, 3)."""
        ut = np.ascontiguousarray(np.asarray(u, float).reshape(-1, 3).T)
        rt = np.ascontiguousarray(np.asarray(rot, float).transpose(1, 2, 0))
        energy, force, torque, energies = self.evaluate_cm(ut, rt)
        return ForceResult(energy, force.T, torque.T, energies if parts else {})

    def evaluate_cm(self, ut: np.ndarray, rt: np.ndarray):
        """Component-major :meth:`evaluate`: ut (3, N) and rt (3, 3, N) with rt[i, j] =
        rot[:, i, j]; returns (energy, force (3, N), torque (3, N), energy by effect)."""
        kin = _Kinematics(self, ut, rt)
        m = self.asm.n_links
        # link terms, rows: force on A, force on B, torque on A, torque on B
        acc = np.zeros((4, 3, m))
        energies = {}
        along = np.zeros(m)  # dE/d|AB|, from the normal and volumetric terms
        for name in self.effects:
            energies[name], extra = getattr(self, "_" + name)(kin, acc)
            if extra is not None:
                along += extra
        if along.any():
            _, unit = kin.stretch
            f = along * unit  # dE/dx_B
            acc[0] += f
            acc[1] -= f
        if kin.coef.any():
            t = kin.relative_torque()
            acc[2] -= t
            acc[3] += t
        # (6, 2M): forces then torques, terms on A then on B
        stacked = np.concatenate(
            [np.concatenate([acc[0], acc[1]], axis=1), np.concatenate([acc[2], acc[3]], axis=1)]
        )
        total = self._gather(stacked)
        return float(sum(energies.values())), total[:3], total[3:], energies

    # ------------------------------------------------------------ the effects

    def _normal(self, kin: _Kinematics, acc):
        """1/2 Ks S/D (D^n)^2: dE/d|AB| = k (|AB| - D)."""
        dl, _ = kin.stretch
        kd = self.k_normal * dl
        return 0.5 * vdot(kd, dl), kd

    def _volumetric(self, kin: _Kinematics, acc):
        """1/2 Kv sum V^theta eps^2, eps_A = (1/V^theta_A) sum 1/2 S D^n.

        dE/dD^n_AB = Kv S (eps_A + eps_B)/2 and D^n = -(|AB| - D).
        """
        dl, _ = kin.stretch
        term = -self.half_s * dl
        eps = self._gather(np.concatenate([term, term])[None, :])[0] / self.vtheta
        energy = 0.5 * self.material.Kv * vdot(self.vtheta, eps * eps)
        return energy, -self.material.Kv * self.half_s * (eps[self.a] + eps[self.b])

    def _shear(self, kin: _Kinematics, acc):
        """1/2 sum_e Ks*_e S/D (delta . e_now)^2 (eqs. 19-22).

        delta = (x_B + rot_B (P - X_B)) - (x_A + rot_A (P - X_A)), and e_now is the
        face axis carried by the mean rotation, normalised.
        """
        fa, fb = kin.fa, kin.fb
        la, lb = self.lever_a, self.lever_b
        # rot (P - X) from the rotated frames; the midpoint lever lies along n
        if self.lever_on_n:
            ra, rb = la[0] * fa[0], lb[0] * fb[0]
        else:
            ra = fa[0] * la[0] + fa[1] * la[1] + fa[2] * la[2]
            rb = fb[0] * lb[0] + fb[1] * lb[1] + fb[2] * lb[2]
        # (P - X_A) - (P - X_B) = X_B - X_A = D n
        delta = (kin.du + self.dn) + (rb - ra)
        grad = np.zeros_like(delta)  # dE/d delta
        energy = 0.0
        for col in (1, 2):
            k = self.k_shear[col - 1]
            ea, eb = fa[col], fb[col]
            mean = 0.5 * (ea + eb)
            norm = np.sqrt(_dot(mean, mean))
            e = mean / norm
            c = _dot(delta, e)
            kc = k * c
            energy += 0.5 * vdot(kc, c)
            grad += kc * e
            # dE/d(mean) = k c (delta - c e) / |mean|, shared half and half by e^A, e^B
            gm = (0.5 * kc / norm) * (delta - c * e)
            acc[2] -= _cross(ea, gm)
            acc[3] -= _cross(eb, gm)
        acc[0] += grad
        acc[1] -= grad
        acc[2] += _cross(ra, grad)  # dE/dr_A = -grad
        acc[3] -= _cross(rb, grad)  # dE/dr_B = +grad
        return energy, None

    def _bending(self, kin: _Kinematics, acc):
        """1/2 Ks/D (J st^2 + I^t tn^2 + I^s ns^2) with st, tn, ns of eqs. 29-31."""
        st, tn, ns = kin.relative
        kj, kt, ks = self.k_bend
        gst, gtn, gns = kj * st, kt * tn, ks * ns
        kin.coef[0] += gst
        kin.coef[1] += gtn
        kin.coef[2] += gns
        return 0.5 * (vdot(gst, st) + vdot(gtn, tn) + vdot(gns, ns)), None

    def _volumetric_bending(self, kin: _Kinematics, acc):
        """1/2 Kv sum V^theta |eps^theta|^2 with eqs. 33-37; its gradient is eq. 39.

        Exactly, V^s . t^A = V^s . t^B = -ns and V^t . s^A = V^t . s^B = -tn, so eqs.
        35-36 read u^A = -d^s ns s^A + d^t tn t^A (and B alike): the volumetric
        bending vector is built from the bending measures of eqs. 30-31.
        """
        (_, sa, ta), (_, sb, tb) = kin.fa, kin.fb
        _, tn, ns = kin.relative
        cs, ct = -self.ds * ns, self.dt * tn
        ua = cs * sa + ct * ta  # eq. 35
        ub = cs * sb + ct * tb  # eq. 36
        hs = self.half_s
        eps = self._gather(np.concatenate([hs * ua, hs * ub], axis=1)) / self.vtheta
        kv = self.material.Kv
        energy = 0.5 * kv * vdot(self.vtheta, _dot(eps, eps))
        ga = (kv * hs) * eps[:, self.a]  # dE/du^A
        gb = (kv * hs) * eps[:, self.b]  # dE/du^B
        # through ns and tn, then through the carried axes s^A, t^A (s^B, t^B)
        kin.coef[2] -= self.ds * (_dot(ga, sa) + _dot(gb, sb))
        kin.coef[1] += self.dt * (_dot(ga, ta) + _dot(gb, tb))
        acc[2] -= _cross(ua, ga)
        acc[3] -= _cross(ub, gb)
        return energy, None


def forces(
    asm: Assembly,
    material: Material,
    effects: Iterable[str],
    options: Options,
    positions: np.ndarray,
    rotations: np.ndarray,
) -> ForceResult:
    """Energy, forces and torques at a finite configuration (the signature of ``energy``)."""
    model = ForceModel(asm, material, effects, options)
    return model.evaluate(np.asarray(positions, float) - asm.positions, rotations, parts=True)
