"""Build an assembly from the ``[geometry]`` section of a scene (a plain dict).

The schema is documented in ``docs/scenes.md``. Every bad value raises
:class:`~staticdem.errors.SceneError` naming its key path, e.g. ``geometry.seeds.spacing``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import seeds as sd
from .errors import GeometryError, SceneError
from .geometry import Assembly, beam, block, plate_from_tessellation
from .tessellation import voronoi_2d

SEED_METHODS = ("lattice", "jittered", "poisson")
#: The [geometry] keys each kind reads; any other is refused rather than ignored.
KIND_KEYS = {
    "plate": ("kind", "size", "center", "polygon", "thickness", "seeds"),
    "beam": ("kind", "length", "section", "seeds"),
    "block": ("kind", "size", "center", "seeds"),
}
#: The [geometry.seeds] keys each kind reads.
SEED_KEYS = {
    "plate": ("method", "spacing", "jitter", "seed", "rng", "lloyd", "rings", "rows"),
    "beam": ("method", "spacing", "jitter", "seed"),
    "block": ("method", "spacing", "jitter", "seed", "rng"),
}


def _positive(spec: dict, key: str, path: str, default: Any = ...) -> float:
    value = _get(spec, key, path, default=default)
    if not np.isfinite(value) or value <= 0:
        raise SceneError(f"{path}.{key}: must be > 0, got {spec.get(key)!r}")
    return value


def _get(spec: dict, key: str, path: str, kind=float, default: Any = ...):
    if key not in spec:
        if default is ...:
            raise SceneError(f"{path}.{key}: missing required key")
        return default
    value = spec[key]
    try:
        if kind is float:
            if isinstance(value, bool):
                raise TypeError
            return float(value)
        if kind is int:
            if isinstance(value, bool) or int(value) != value:
                raise TypeError
            return int(value)
        if kind is str:
            if not isinstance(value, str):
                raise TypeError
            return value
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise SceneError(f"{path}.{key}: expected {kind.__name__}, got {value!r}") from None


def _vector(spec, key, path, size, default=...):
    value = _get(spec, key, path, kind=np.ndarray, default=default)
    if value is None:
        return None
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise SceneError(f"{path}.{key}: expected a list of {size} numbers, got {spec.get(key)!r}")
    return arr


def plate_outline(spec: dict, path: str = "geometry") -> np.ndarray:
    """The plate's convex outline: ``polygon`` or a rectangle ``size`` about ``center``."""
    if "polygon" in spec:
        poly = _get(spec, "polygon", path, kind=np.ndarray)
        if poly.ndim != 2 or poly.shape[1] != 2:
            raise SceneError(f"{path}.polygon: expected a list of [x, y] pairs")
        return poly
    size = _vector(spec, "size", path, 2)
    if np.any(size <= 0):
        raise SceneError(f"{path}.size: every side must be > 0, got {spec['size']!r}")
    center = _vector(spec, "center", path, 2, default=[0.0, 0.0])
    lo, hi = center - size / 2, center + size / 2
    return np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])


def seed_rng(spec: dict, path: str = "geometry.seeds") -> str:
    """``rng``: "stream" (numpy's generator over the whole lattice) or "counter" (a hash)."""
    rng = _get(spec, "rng", path, kind=str, default="stream")
    if rng not in sd.RNG_CHOICES:
        raise SceneError(f"{path}.rng: expected one of {sd.RNG_CHOICES}, got {rng!r}")
    return rng


def jittered_lattice(lo, hi, spacing: float, amplitude: float, seed: int, rng: str) -> np.ndarray:
    """The lattice of the box, jittered by the stream or by the counter-based hash."""
    fill = sd.lattice(lo, hi, spacing)
    step = sd.lattice_spacing(lo, hi, spacing)
    if rng == "counter":
        return sd.jitter_counter(fill, np.arange(len(fill)), step, amplitude, seed)
    return sd.jitter(fill, step, amplitude, seed=seed)


def plate_seeds(spec: dict, polygon: np.ndarray, path: str = "geometry.seeds") -> np.ndarray:
    """2D seeds for a plate: fill (lattice, jittered or Poisson), conforming rows, Lloyd."""
    method = _get(spec, "method", path, kind=str, default="jittered")
    if method not in SEED_METHODS:
        raise SceneError(f"{path}.method: expected one of {SEED_METHODS}, got {method!r}")
    spacing = _positive(spec, "spacing", path)
    seed = _get(spec, "seed", path, kind=int, default=0)
    rng = seed_rng(spec, path)
    lo, hi = polygon.min(axis=0), polygon.max(axis=0)
    try:
        if method == "poisson":
            fill = sd.poisson_disk(lo, hi, spacing, seed=seed)
        elif method == "jittered":
            amplitude = _get(spec, "jitter", path, default=0.25)
            fill = jittered_lattice(lo, hi, spacing, amplitude, seed, rng)
        else:
            fill = sd.lattice(lo, hi, spacing)
        conforming = [np.empty((0, 2))]
        for k, ring in enumerate(spec.get("rings", [])):
            rp = f"{path}.rings[{k}]"
            conforming.append(
                sd.circle_rings(
                    _vector(ring, "center", rp, 2, default=[0.0, 0.0]),
                    _get(ring, "radius", rp),
                    _get(ring, "spacing", rp, default=spacing),
                    inner=_get(ring, "inner", rp, kind=int, default=0),
                    outer=_get(ring, "outer", rp, kind=int, default=0),
                )
            )
        for k, rows in enumerate(spec.get("rows", [])):
            rp = f"{path}.rows[{k}]"
            conforming.append(
                sd.rectangle_rows(
                    _vector(rows, "lower", rp, 2),
                    _vector(rows, "upper", rp, 2),
                    _get(rows, "spacing", rp, default=spacing),
                    offsets=tuple(_get(rows, "offsets", rp, kind=np.ndarray, default=[0.0])),
                )
            )
        margin = 1e-3 * spacing
        conforming = np.vstack(conforming)
        conforming = conforming[sd.inside_polygon(conforming, polygon, margin)]
        fill = fill[sd.inside_polygon(fill, polygon, margin)]
        points, fixed = sd.combine(conforming, fill, 0.75 * spacing)
        return sd.lloyd(points, polygon, _get(spec, "lloyd", path, kind=int, default=0), fixed)
    except GeometryError as exc:
        raise SceneError(f"{path}: {exc}") from None


def check_keys(spec: dict, seeds_spec: dict, kind: str, path: str = "geometry") -> None:
    """A SceneError for the first key of ``[geometry]`` or its seeds a ``kind`` ignores."""
    for table, known, where in (
        (spec, KIND_KEYS[kind], path),
        (seeds_spec, SEED_KEYS[kind], f"{path}.seeds"),
    ):
        for key in table:
            if key not in known:
                raise SceneError(f"{where}.{key}: not used by a {kind}")


def build_geometry(spec: dict, path: str = "geometry") -> Assembly:
    """Build the assembly described by a ``[geometry]`` table."""
    if not isinstance(spec, dict):
        raise SceneError(f"{path}: expected a table, got {type(spec).__name__}")
    kind = _get(spec, "kind", path, kind=str, default="plate")
    if kind not in KIND_KEYS:
        raise SceneError(f"{path}.kind: expected one of {tuple(KIND_KEYS)}, got {kind!r}")
    seeds_spec = spec.get("seeds", {})
    check_keys(spec, seeds_spec, kind, path)
    try:
        if kind == "plate":
            thickness = _positive(spec, "thickness", path)
            polygon = plate_outline(spec, path)
            points = plate_seeds(seeds_spec, polygon, f"{path}.seeds")
            return plate_from_tessellation(voronoi_2d(points, polygon), thickness)
        if kind == "beam":
            return _beam(spec, seeds_spec, path)
        if kind == "block":
            return _block(spec, seeds_spec, path)
    except GeometryError as exc:
        raise SceneError(f"{path}: {exc}") from None
    raise SceneError(f"{path}.kind: expected one of ('plate', 'beam', 'block'), got {kind!r}")


def _section(spec: dict, path: str) -> np.ndarray:
    shape = _get(spec, "shape", path, kind=str, default="rectangle")
    if shape == "rectangle":
        w, h = _get(spec, "width", path), _get(spec, "height", path)
        return np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]])
    if shape == "circle":
        r = _get(spec, "radius", path)
        m = _get(spec, "sides", path, kind=int, default=32)
        phi = 2 * np.pi * np.arange(m) / m
        return r * np.column_stack([np.cos(phi), np.sin(phi)])
    raise SceneError(f"{path}.shape: expected 'rectangle' or 'circle', got {shape!r}")


def _beam(spec, seeds_spec, path) -> Assembly:
    length = _positive(spec, "length", path)
    section = _section(spec.get("section", {}), f"{path}.section")
    sp = f"{path}.seeds"
    spacing = _positive(seeds_spec, "spacing", sp)
    n = round(length / spacing)
    if n < 2:
        raise SceneError(
            f"{sp}.spacing: {spacing:g} leaves fewer than 2 particles on length {length:g}"
        )
    x = (np.arange(n) + 0.5) * length / n
    method = _get(seeds_spec, "method", sp, kind=str, default="lattice")
    if method == "jittered":
        x = np.sort(
            sd.jitter(
                x[:, None],
                length / n,
                _get(seeds_spec, "jitter", sp, default=0.25),
                seed=_get(seeds_spec, "seed", sp, kind=int, default=0),
            )[:, 0]
        )
    elif method != "lattice":
        raise SceneError(f"{sp}.method: a beam takes 'lattice' or 'jittered', got {method!r}")
    return beam(x, length, section)


def _block(spec, seeds_spec, path) -> Assembly:
    size = _vector(spec, "size", path, 3)
    if np.any(size <= 0):
        raise SceneError(f"{path}.size: every side must be > 0, got {spec['size']!r}")
    center = _vector(spec, "center", path, 3, default=[0.0, 0.0, 0.0])
    lo, hi = center - size / 2, center + size / 2
    sp = f"{path}.seeds"
    method = _get(seeds_spec, "method", sp, kind=str, default="jittered")
    spacing = _positive(seeds_spec, "spacing", sp)
    seed = _get(seeds_spec, "seed", sp, kind=int, default=0)
    rng = seed_rng(seeds_spec, sp)
    if method == "poisson":
        points = sd.poisson_disk(lo, hi, spacing, seed=seed)
    elif method == "jittered":
        amplitude = _get(seeds_spec, "jitter", sp, default=0.25)
        points = jittered_lattice(lo, hi, spacing, amplitude, seed, rng)
    elif method == "lattice":
        points = sd.lattice(lo, hi, spacing)
    else:
        raise SceneError(f"{sp}.method: expected one of {SEED_METHODS}, got {method!r}")
    return block(points, lo, hi)
