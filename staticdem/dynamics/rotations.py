"""Vectorised rotation helpers: rotation vectors, matrices and cross-product matrices."""

from __future__ import annotations

import numpy as np


def skew(v: np.ndarray) -> np.ndarray:
    """(..., 3, 3) cross-product matrices [v]x, with [v]x w = v x w."""
    v = np.asarray(v, float)
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def rotvec_to_matrix(v: np.ndarray) -> np.ndarray:
    """exp([v]x) for rotation vectors v (..., 3), by Rodrigues' formula.

    The coefficients sin(a)/a and (1 - cos(a))/a^2 are evaluated by their series
    below a = 1e-4, so that small rotations keep full relative precision.
    """
    v = np.asarray(v, float)
    a2 = np.einsum("...i,...i->...", v, v)
    a = np.sqrt(a2)
    small = a < 1e-4
    safe = np.where(small, 1.0, a)
    c1 = np.where(small, 1.0 - a2 / 6.0, np.sin(safe) / safe)
    c2 = np.where(small, 0.5 - a2 / 24.0, (1.0 - np.cos(safe)) / (safe * safe))
    k = skew(v)
    return np.eye(3) + c1[..., None, None] * k + c2[..., None, None] * (k @ k)


def matrix_to_rotvec(r: np.ndarray) -> np.ndarray:
    """The rotation vector (..., 3) of rotation matrices (..., 3, 3), angle in [0, pi].

    From the axial vector w of the skew part (|w| = sin a) and cos a = (tr R - 1)/2:
    v = a w / sin a, by its series below a = 1e-4. Angles within 0.1 of pi, where the
    skew part vanishes, go through scipy.
    """
    r = np.asarray(r, float)
    flat = r.reshape(-1, 3, 3)
    w = 0.5 * np.stack(
        [
            flat[:, 2, 1] - flat[:, 1, 2],
            flat[:, 0, 2] - flat[:, 2, 0],
            flat[:, 1, 0] - flat[:, 0, 1],
        ],
        axis=1,
    )
    sin = np.linalg.norm(w, axis=1)
    cos = 0.5 * (flat[:, 0, 0] + flat[:, 1, 1] + flat[:, 2, 2] - 1.0)
    angle = np.arctan2(sin, cos)
    small = angle < 1e-4
    factor = np.where(small, 1.0 + angle**2 / 6.0, angle / np.where(small, 1.0, sin))
    out = factor[:, None] * w
    near_pi = angle > np.pi - 0.1
    if np.any(near_pi):
        from scipy.spatial.transform import Rotation

        out[near_pi] = Rotation.from_matrix(flat[near_pi]).as_rotvec()
    return out.reshape(*r.shape[:-2], 3)


def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (N, 3) arrays (faster than np.cross for small N)."""
    u0, u1, u2 = u[:, 0], u[:, 1], u[:, 2]
    v0, v1, v2 = v[:, 0], v[:, 1], v[:, 2]
    return np.column_stack([u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0])


def orthonormalise(r: np.ndarray) -> np.ndarray:
    """One Newton step towards the polar factor, R <- (3 R - R R^T R) / 2.

    For an R within 1e-12 of a rotation this restores orthogonality to rounding;
    it is applied now and then to stop the round-off of many steps accumulating.
    """
    return 1.5 * r - 0.5 * (r @ np.swapaxes(r, -1, -2) @ r)
