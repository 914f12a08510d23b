"""Regions, supports and loads: from scene tables to constrained DOFs and a load vector.

A region selects particles by their reference position. A support holds some of the
six DOFs of the particles of a region at given values. A load adds to the force and
moment vector f (6 entries per particle, like the displacement vector).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .assembly import DOF_NAMES
from .errors import SceneError
from .geometry import Assembly

SUPPORT_KINDS = {
    "clamped": DOF_NAMES,
    "simply_supported": ("ux", "uy", "uz"),
    "pinned": ("ux", "uy", "uz"),
    "fixed": None,  # the DOFs are listed in ``dofs``
    "prescribed": None,  # values given in ``displacement`` / ``rotation``
}
REGION_KEYS = ("all", "outside_circle", "inside_circle", "box", "side", "particles", "point")
SIDES = ("x-", "x+", "y-", "y+", "z-", "z+")


@dataclass(frozen=True)
class Constraints:
    """Held DOFs: a (6N,) mask and the (6N,) prescribed values (zero where free)."""

    mask: np.ndarray
    values: np.ndarray
    clamped: np.ndarray  # (N,) particles of a "clamped" support: built into a rigid wall

    @property
    def particles(self) -> np.ndarray:
        """(N,) mask of particles with any held DOF."""
        return self.mask.reshape(-1, 6).any(axis=1)


class Frame(Protocol):
    """What a region needs from the whole assembly when ``asm`` is one rank's piece of it.

    Without a frame (serial runs) everything is read from ``asm`` itself. A distributed
    run (:mod:`staticdem.distributed`) passes one whose methods are collective: every
    rank calls them in the same order.
    """

    scale: float  # the largest extent of all particle positions

    def extreme(self, values: np.ndarray, upper: bool) -> float:
        """The global max (``upper``) or min of values spread over the ranks."""
        ...

    def nearest(self, distances: np.ndarray) -> np.ndarray:
        """Local indices (zero or more copies) of the globally nearest particle."""
        ...

    def any(self, flag: bool) -> bool:
        """Whether any rank's flag is set."""
        ...

    def refuse(self, path: str, key: str) -> None:
        """Raise SceneError for a region key that a piece cannot evaluate."""
        ...


def _num(spec, key, path, default=...):
    if key not in spec:
        if default is ...:
            raise SceneError(f"{path}.{key}: missing required key")
        return default
    v = spec[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v):
        raise SceneError(f"{path}.{key}: expected a finite number, got {v!r}")
    return float(v)


def _vec(spec, key, path, size, default=...):
    if key not in spec:
        if default is ...:
            raise SceneError(f"{path}.{key}: missing required key")
        return np.asarray(default, float)
    v = spec[key]
    try:
        arr = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (size,) or not np.all(np.isfinite(arr)):
        raise SceneError(f"{path}.{key}: expected a list of {size} finite numbers, got {v!r}")
    return arr


def select(asm: Assembly, region: dict, path: str, frame: Frame | None = None) -> np.ndarray:
    """(N,) mask of the particles in a region table.

    Exactly one of: ``all = true``; ``outside_circle`` / ``inside_circle`` =
    {center, radius} (in the x-y plane; the circle itself counts as outside);
    ``box`` = {lower, upper}; ``side`` = "x-" ... "z+" (particles with a free face on
    that side of the bounding box); ``particles`` = [indices]; ``point`` = [x, y, z]
    (the nearest particle).
    """
    if not isinstance(region, dict):
        raise SceneError(f"{path}: expected a table, got {region!r}")
    keys = [k for k in REGION_KEYS if k in region]
    if len(keys) != 1:
        raise SceneError(f"{path}: give exactly one of {REGION_KEYS}, got {sorted(region)}")
    key = keys[0]
    x = asm.positions
    scale = frame.scale if frame is not None else float(np.max(np.ptp(x, axis=0))) or 1.0
    tol = 1e-9 * scale
    if key == "all":
        mask = np.full(asm.n_particles, bool(region["all"]))
    elif key in ("outside_circle", "inside_circle"):
        spec = region[key] if isinstance(region[key], dict) else {}
        c = _vec(spec, "center", f"{path}.{key}", 2, default=[0.0, 0.0])
        r = np.hypot(x[:, 0] - c[0], x[:, 1] - c[1])
        radius = _num(spec, "radius", f"{path}.{key}")
        mask = r >= radius - tol if key == "outside_circle" else r < radius - tol
    elif key == "box":
        spec = region[key] if isinstance(region[key], dict) else {}
        lo = _vec(spec, "lower", f"{path}.box", 3)
        hi = _vec(spec, "upper", f"{path}.box", 3)
        mask = np.all((x >= lo - tol) & (x <= hi + tol), axis=1)
    elif key == "side":
        mask = _side(asm, region[key], path, frame)
    elif key == "particles":
        if frame is not None:
            frame.refuse(path, key)
        ids = np.asarray(region[key])
        if (
            ids.ndim != 1
            or ids.dtype.kind not in "iu"
            or np.any(ids < 0)
            or np.any(ids >= asm.n_particles)
        ):
            raise SceneError(
                f"{path}.particles: expected indices in [0, {asm.n_particles}), got {region[key]!r}"
            )
        mask = np.zeros(asm.n_particles, bool)
        mask[ids] = True
    else:
        p = _vec(region, "point", path, 3)
        mask = np.zeros(asm.n_particles, bool)
        mask[_nearest(x, p, frame)] = True
    if not (frame.any(bool(mask.any())) if frame is not None else mask.any()):
        raise SceneError(f"{path}: the region {key} selects no particle")
    return mask


def _nearest(x: np.ndarray, point: np.ndarray, frame: Frame | None) -> np.ndarray:
    """Index (or, on a piece, local copies) of the particle nearest ``point``."""
    distances = np.linalg.norm(x - point, axis=1)
    if frame is not None:
        return frame.nearest(distances)
    return np.array([int(np.argmin(distances))])


def side_faces(asm: Assembly, side, path: str, frame: Frame | None = None) -> np.ndarray:
    """Indices of the free faces on one side ("x-" ... "z+") of the bounding box."""
    if side not in SIDES:
        raise SceneError(f"{path}.side: expected one of {SIDES}, got {side!r}")
    axis, upper = "xyz".index(side[0]), side[1] == "+"
    coord = asm.free_centroids[:, axis]
    if frame is not None:
        extreme = frame.extreme(coord, upper)
        scale = frame.scale
    else:
        extreme = coord.max() if upper else coord.min()
        scale = float(np.max(np.ptp(asm.positions, axis=0))) or 1.0
    on_side = np.abs(coord - extreme) <= 1e-9 * scale + 1e-9 * abs(extreme)
    facing = asm.free_normals[:, axis] * (1.0 if upper else -1.0) > 0.5
    return np.flatnonzero(on_side & facing)


def _side(asm: Assembly, side, path: str, frame: Frame | None = None) -> np.ndarray:
    mask = np.zeros(asm.n_particles, bool)
    mask[asm.free_cells[side_faces(asm, side, path, frame)]] = True
    return mask


def tables(items, path: str):
    """(key path, table) for each table of a ``[[path]]`` array, refusing anything else."""
    if not isinstance(items, list | tuple):
        raise SceneError(
            f"{path}: expected a list of tables ([[{path}]]), got {type(items).__name__}"
        )
    for k, spec in enumerate(items):
        if not isinstance(spec, dict):
            raise SceneError(f"{path}[{k}]: expected a table, got {spec!r}")
        yield f"{path}[{k}]", spec


def constraints(
    asm: Assembly, supports: list, path: str = "supports", frame: Frame | None = None
) -> Constraints:
    """Build the held-DOF mask and values from a list of support tables.

    Each table has a region (see :func:`select`) and ``kind``: "clamped" (all 6 DOFs
    held at zero: the body is built into a rigid wall there, which the volumetric
    strains' boundary treatment keys on),
    "simply_supported" or "pinned" (the 3 translations), "fixed" (the DOFs listed in
    ``dofs``, among ux uy uz rx ry rz) or "prescribed" (``displacement`` [3] and/or
    ``rotation`` [3] held at the given values).
    """
    n = asm.n_particles
    mask = np.zeros((n, 6), bool)
    values = np.zeros((n, 6))
    clamped = np.zeros(n, bool)
    for p, spec in tables(supports, path):
        kind = spec.get("kind", "clamped")
        if not isinstance(kind, str) or kind not in SUPPORT_KINDS:
            raise SceneError(f"{p}.kind: expected one of {tuple(SUPPORT_KINDS)}, got {kind!r}")
        sel = select(asm, {r: spec[r] for r in REGION_KEYS if r in spec}, p, frame)
        if kind == "prescribed":
            cols, vals = [], []
            for key, offset in (("displacement", 0), ("rotation", 3)):
                if key in spec:
                    cols += [offset, offset + 1, offset + 2]
                    vals += list(_vec(spec, key, p, 3))
            if not cols:
                raise SceneError(
                    f"{p}: a prescribed support needs 'displacement' and/or 'rotation'"
                )
            mask[np.ix_(sel, cols)] = True
            values[np.ix_(sel, cols)] = vals
            continue
        if kind == "clamped":
            clamped |= sel
        dofs = spec.get("dofs") if kind == "fixed" else SUPPORT_KINDS[kind]
        if not isinstance(dofs, list | tuple) or not dofs or any(d not in DOF_NAMES for d in dofs):
            raise SceneError(f"{p}.dofs: expected a list from {DOF_NAMES}, got {dofs!r}")
        mask[np.ix_(sel, [DOF_NAMES.index(d) for d in dofs])] = True
    return Constraints(mask.ravel(), values.ravel(), clamped)


#: The keys each load type reads, beside ``type`` (and a region where it takes one).
LOAD_KEYS = {
    "pressure": ("value",),
    "traction": ("traction",),
    "gravity": ("acceleration",),
    "point_force": ("point", "force"),
    "point_moment": ("point", "moment"),
}
TAKES_REGION = ("pressure", "gravity")


def load_vector(
    asm: Assembly, loads: list, density: float, path: str = "loads", frame: Frame | None = None
) -> np.ndarray:
    """The (6N,) force and moment vector of a list of load tables.

    Types: "pressure" (``value`` in Pa on a plate, along +z, so a negative value pushes
    down; optionally restricted to a region), "traction" (``traction`` [3] in Pa on the
    free faces of a ``side``), "point_force" (``force`` [3] at the particle nearest
    ``point``), "point_moment" (``moment`` [3] likewise), "gravity" (``acceleration``
    [3] times each particle's mass, optionally in a region). A key the type does not
    read is refused rather than ignored.
    """
    f = np.zeros((asm.n_particles, 6))
    for p, spec in tables(loads, path):
        kind = spec.get("type")
        if not isinstance(kind, str) or kind not in LOAD_KEYS:
            raise SceneError(f"{p}.type: expected one of {tuple(LOAD_KEYS)}, got {kind!r}")
        allowed = {"type", *LOAD_KEYS[kind]} | (set(REGION_KEYS) if kind in TAKES_REGION else set())
        allowed |= {"side"} if kind == "traction" else set()
        for key in spec:
            if key not in allowed:
                raise SceneError(f"{p}.{key}: not used by a {kind} load")
        region = {r: spec[r] for r in REGION_KEYS if r in spec and kind in TAKES_REGION}
        if kind == "pressure":
            if asm.kind != "plate":
                raise SceneError(f"{p}.type: pressure needs a plate, this is a {asm.kind}")
            sel = select(asm, region, p, frame) if region else np.ones(asm.n_particles, bool)
            f[sel, 2] += _num(spec, "value", p) * asm.volumes[sel] / asm.thickness
        elif kind == "gravity":
            sel = select(asm, region, p, frame) if region else np.ones(asm.n_particles, bool)
            f[sel, :3] += (
                density * asm.volumes[sel, None] * _vec(spec, "acceleration", p, 3)[None, :]
            )
        elif kind == "traction":
            faces = side_faces(asm, spec.get("side"), p, frame)
            force = asm.free_areas[faces, None] * _vec(spec, "traction", p, 3)[None, :]
            for col in range(3):
                f[:, col] += np.bincount(asm.free_cells[faces], force[:, col], asm.n_particles)
        else:
            i = _nearest(asm.positions, _vec(spec, "point", p, 3), frame)
            key, cols = ("force", slice(0, 3)) if kind == "point_force" else ("moment", slice(3, 6))
            f[i, cols] += _vec(spec, key, p, 3)[None, :]
    return f.ravel()
