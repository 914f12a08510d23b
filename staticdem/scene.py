"""Scenes: a TOML file (or dict) that says what to build, hold, load, solve and report.

>>> from staticdem.scene import load_scene, run
>>> result = run(load_scene("cases/clamped_circular_plate.toml"))   # doctest: +SKIP
>>> result.probes["centre"]["uz"]                                     # doctest: +SKIP

The schema is in ``docs/scenes.md``. Unknown keys are refused with a suggestion.
"""

from __future__ import annotations

import difflib
import time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import analytic
from .assembly import DOF_NAMES, curvature_modes, rigid_modes, strains
from .builders import build_geometry
from .effects import EFFECTS, Options
from .effects.base import LEVER_CHOICES, TORSION_CHOICES
from .errors import SceneError
from .geometry import Assembly
from .material import Material
from .post import PROBE_METHODS, probe
from .solve import LinearSolver, Solution, SolverSettings, check_supports
from .subsystems import Subsystem, auto_effects, build_subsystems, describe, dof_groups
from .supports import Constraints, constraints, load_vector

_REGION = {
    "all": None,
    "outside_circle": {"center": None, "radius": None},
    "inside_circle": {"center": None, "radius": None},
    "box": {"lower": None, "upper": None},
    "side": None,
    "particles": None,
    "point": None,
}
_SEEDS = {
    "method": None,
    "spacing": None,
    "jitter": None,
    "seed": None,
    "rng": None,
    "lloyd": None,
    "rings": [{"center": None, "radius": None, "spacing": None, "inner": None, "outer": None}],
    "rows": [{"lower": None, "upper": None, "spacing": None, "offsets": None}],
}
SCHEMA: dict[str, Any] = {
    "title": None,
    "geometry": {
        "kind": None,
        "size": None,
        "center": None,
        "polygon": None,
        "thickness": None,
        "length": None,
        "section": {"shape": None, "width": None, "height": None, "radius": None, "sides": None},
        "seeds": _SEEDS,
    },
    "material": {"E": None, "nu": None, "density": None},
    "effects": {
        "include": None,
        "locking_reduction": None,
        "torsion": None,
        "lever": None,
        "boundary_volume": None,
    },
    "supports": [
        {
            "kind": None,
            "dofs": None,
            "displacement": None,
            "rotation": None,
            "values": None,
            **_REGION,
        }
    ],
    "loads": [
        {
            "type": None,
            "value": None,
            "force": None,
            "moment": None,
            "acceleration": None,
            "traction": None,
            **_REGION,
        }
    ],
    "solver": {
        "method": None,
        "tol": None,
        "maxiter": None,
        "reduce": None,
        "options": None,
        "distributed": None,  # read by staticdem.distributed (solver.method = "petsc")
    },
    "probes": [{"name": None, "point": None, "method": None, "radius": None}],
    "reference": {"type": None, "center": None, "radius": None, "pressure": None},
    # read by staticdem.dynamics (docs/dynamics.md); the static run ignores it
    "dynamics": {
        "mode": None,
        "duration": None,
        "steps": None,
        "dt": None,
        "cfl": None,
        "dt_bound": None,
        "damping": None,
        "stop_tol": None,
        "initial_state": None,
        "initial_velocity": [{"velocity": None, "angular_velocity": None, **_REGION}],
        "load": {"shape": None, "time": None, "table": None, "follower": None},
        "series_every": None,
        "output_every": None,
    },
}
ALL_EFFECTS = tuple(EFFECTS)
REFERENCES = ("clamped_circular_plate",)


def suggest(word: str, known: list[str]) -> list[str]:
    """The known name closest to ``word``, ignoring case; empty when none is close."""
    lowered = {k.lower(): k for k in known}
    close = difflib.get_close_matches(word.lower(), list(lowered), n=1)
    return [lowered[c] for c in close]


def check_keys(data: Any, schema: Any, path: str = "") -> None:
    """Refuse keys the schema does not know, suggesting the nearest known one."""
    if schema is None:
        return
    if isinstance(schema, list):
        if not isinstance(data, list):
            raise SceneError(
                f"{path}: expected a list of tables ([[{path}]]), got {type(data).__name__}"
            )
        for k, item in enumerate(data):
            check_keys(item, schema[0], f"{path}[{k}]")
        return
    if not isinstance(data, dict):
        raise SceneError(f"{path or 'scene'}: expected a table, got {type(data).__name__}")
    for key, value in data.items():
        here = f"{path}.{key}" if path else str(key)
        if key not in schema:
            close = suggest(str(key), list(schema))
            hint = (
                f"; did you mean {close[0]!r}?" if close else f"; known keys: {', '.join(schema)}"
            )
            raise SceneError(f"{here}: unknown key{hint}")
        check_keys(value, schema[key], here)


@dataclass(frozen=True)
class Scene:
    """A validated scene: its raw tables, and the pieces built from them."""

    data: dict
    material: Material
    effects: tuple[str, ...]
    options: dict
    solver: SolverSettings
    name: str = "scene"
    dropped: dict[str, str] = field(default_factory=dict)  # effect -> why "auto" left it out


@dataclass
class Result:
    """Everything a run produced: fields as arrays, timings and probe readings."""

    scene: Scene
    assembly: Assembly
    displacement: np.ndarray  # (N, 6): ux uy uz rx ry rz
    constraints: Constraints
    solution: Solution
    timings: dict[str, float]
    probes: dict[str, dict[str, float]] = field(default_factory=dict)
    reference: dict[str, float] | None = None
    simulated: list[str] = field(default_factory=list)  # what was solved, and why the rest was not
    subsystems: list[dict] = field(default_factory=list)

    def summary(self) -> dict:
        """The JSON-ready summary written to ``summary.json``."""
        return {
            "scene": self.scene.name,
            "kind": self.assembly.kind,
            "n_particles": self.assembly.n_particles,
            "n_links": self.assembly.n_links,
            "n_dofs": int(self.displacement.size),
            "n_held_dofs": int(self.constraints.mask.sum()),
            "effects": list(self.scene.effects),
            "options": self.scene.options,
            "solver": {
                "method": self.solution.method,
                "tol": self.scene.solver.tol,
                "iterations": self.solution.iterations,
                "convergence_factor": self.solution.convergence_factor,
            },
            "simulated": self.simulated,
            "subsystems": self.subsystems,
            "residual": self.solution.residual,
            "residual_floor": self.solution.residual_floor,
            "seconds": self.timings,
            "probes": self.probes,
            "reference": self.reference,
        }


def load_scene(source: str | Path | dict) -> Scene:
    """Read and validate a scene from a TOML path or a dict."""
    if isinstance(source, dict):
        data, name = source, str(source.get("title", "scene"))
    else:
        path = Path(source)
        try:
            with path.open("rb") as fh:
                data = tomllib.load(fh)
        except FileNotFoundError:
            raise SceneError(f"scene: no such file {str(path)!r}") from None
        except tomllib.TOMLDecodeError as exc:
            raise SceneError(f"scene: {path} is not valid TOML ({exc})") from None
        name = str(data.get("title", path.stem))
    check_keys(data, SCHEMA)
    for section in ("geometry", "material"):
        if section not in data:
            raise SceneError(f"{section}: missing required section [{section}]")
    mat = data["material"]
    for key in ("E", "nu"):
        if key not in mat:
            raise SceneError(f"material.{key}: missing required key")
    material = Material(mat["E"], mat["nu"], mat.get("density", 1.0))
    eff = data.get("effects", {})
    include = eff.get("include", "auto")
    dropped: dict[str, str] = {}
    if include == "all":
        include = list(ALL_EFFECTS)
    elif include == "auto":
        auto, dropped = auto_effects(material)
        include = list(auto)
    if not isinstance(include, list) or not include:
        raise SceneError(
            f'effects.include: expected "all" or a non-empty list of {ALL_EFFECTS}, got {include!r}'
        )
    for name_ in include:
        if not isinstance(name_, str) or name_ not in EFFECTS:
            close = suggest(str(name_), list(ALL_EFFECTS))
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise SceneError(f"effects.include: unknown effect {name_!r}{hint}")
    options = {
        "locking_reduction": _bool(eff, "locking_reduction", True),
        "torsion": eff.get("torsion", "auto"),
        "lever": eff.get("lever", "midpoint"),
        "boundary_volume": _bool(eff, "boundary_volume", True),
    }
    for key, choices in (
        ("torsion", TORSION_CHOICES),
        ("lever", LEVER_CHOICES),
    ):
        if options[key] not in choices:
            raise SceneError(f"effects.{key}: expected one of {choices}, got {options[key]!r}")
    sol = data.get("solver", {})
    solver = SolverSettings(
        sol.get("method", "direct"),
        sol.get("tol", 1e-8),
        sol.get("maxiter", 2000),
        sol.get("reduce", True),
        sol.get("options"),
    )
    return Scene(data, material, tuple(dict.fromkeys(include)), options, solver, name, dropped)


def _bool(table: dict, key: str, default: bool) -> bool:
    value = table.get(key, default)
    if not isinstance(value, bool):
        raise SceneError(f"effects.{key}: expected true or false, got {value!r}")
    return value


def run(
    scene: Scene, log: Callable[[str], None] | None = None, assembly: Assembly | None = None
) -> Result:
    """Build, assemble, hold, load and solve a scene; read its probes.

    ``assembly`` skips the geometry stage with one already built from the same
    ``[geometry]`` table (a study that reuses a mesh across materials).
    """
    say = log or (lambda _msg: None)
    timings: dict[str, float] = {}

    def stage(name: str, fn, *args):
        say(f"{name} ...")
        t0 = time.perf_counter()
        out = fn(*args)
        timings[name] = time.perf_counter() - t0
        say(f"{name} done in {timings[name]:.3f} s")
        return out

    data = scene.data
    asm = assembly if assembly is not None else stage("geometry", build_geometry, data["geometry"])
    held = stage("supports", constraints, asm, data.get("supports", []))
    f = load_vector(asm, data.get("loads", []), scene.material.density)
    _check_loads(f, held)
    probes = _probe_specs(data.get("probes", []))
    check_supports(asm, held)
    opts = effect_options(scene, held)
    systems, idle = stage("assembly", assemble_subsystems, asm, scene, opts, f, held)
    sol, reports = stage("solve", solve_subsystems, systems, scene.solver, asm, f.size, held)
    simulated = describe(scene.effects, scene.dropped, systems, idle)
    for line in simulated:
        say(line)
    u = sol.u.reshape(-1, 6)
    result = Result(scene, asm, u, held, sol, timings, simulated=simulated, subsystems=reports)
    t0 = time.perf_counter()
    for name, spec in probes.items():
        value = probe(asm, u, spec["point"], spec["method"], spec["radius"])
        result.probes[name] = dict(zip(DOF_NAMES, map(float, value), strict=True))
    if "reference" in data:
        result.reference = reference_errors(result, data["reference"])
    timings["post"] = time.perf_counter() - t0
    return result


def effect_options(scene: Scene, held: Constraints) -> Options:
    """The effects' options of a scene, with its clamped particles for the boundary treatment."""
    return Options(
        locking_reduction=scene.options["locking_reduction"],
        torsion=scene.options["torsion"],
        lever=scene.options["lever"],
        clamped=held.clamped if scene.options["boundary_volume"] else None,
    )


def assemble_subsystems(
    asm: Assembly,
    scene: Scene,
    opts: Options,
    f: np.ndarray,
    held: Constraints,
    compiled: bool | None = None,
):
    """The loaded decoupled groups' free systems (one group of all 6 DOF types if not reducing).

    ``compiled`` chooses the assembly engine (:func:`~staticdem.subsystems.build_subsystems`).
    """
    parts = strains(asm, scene.material, scene.effects, opts)
    groups = dof_groups(parts) if scene.solver.reduce else [tuple(range(6))]
    matrix_free = scene.solver.method == "matrix_free"
    return build_subsystems(parts, f, held.mask, held.values, groups, matrix_free, compiled)


def solve_subsystems(
    systems: list[Subsystem],
    settings: SolverSettings,
    asm: Assembly,
    n_dofs: int,
    held: Constraints,
) -> tuple[Solution, list[dict]]:
    """Solve each group on its own; combine into one displacement vector and residual."""
    t0 = time.perf_counter()
    u = held.values.copy()
    modes = rigid_modes(asm.positions)
    if asm.kind == "plate":
        modes = np.hstack([modes, curvature_modes(asm.positions)])
    reports, num, den, floor_num = [], 0.0, 0.0, 0.0
    iters, factors = 0, []
    for system in systems:
        t_setup = time.perf_counter()
        solver = LinearSolver(system.K, settings, modes[system.dofs], system.dofs)
        t_iterate = time.perf_counter()
        x, rep = solver.solve(system.rhs)
        u[system.dofs] = x
        norm_b = float(np.linalg.norm(system.rhs))
        num += (rep.residual * norm_b) ** 2
        floor_num += (rep.residual_floor * norm_b) ** 2
        den += norm_b**2
        iters = max(iters, rep.iterations)
        if rep.convergence_factor is not None:
            factors.append(rep.convergence_factor)
        reports.append(
            {
                "name": system.name,
                "free_dofs": int(system.dofs.size),
                "method": rep.method,
                "residual": rep.residual,
                "iterations": rep.iterations,
                "convergence_factor": rep.convergence_factor,
                "reason": rep.reason,
                "strain_rows": system.rows_kept,
                "strain_rows_total": system.rows_total,
                "assembly": system.assembly,
                "setup_seconds": t_iterate - t_setup,
                "solve_seconds": time.perf_counter() - t_iterate,
            }
        )
    residual = float(np.sqrt(num / den)) if den else 0.0
    floor = float(np.sqrt(floor_num / den)) if den else 0.0
    method = "+".join(sorted({r["method"] for r in reports})) or settings.method
    sol = Solution(
        u,
        residual,
        method,
        iters,
        time.perf_counter() - t0,
        max(factors) if factors else None,
        floor,
    )
    return sol, reports


def _probe_specs(specs: list) -> dict[str, dict]:
    """Validate the probe tables before the solve, so that a typo costs no solve."""
    out = {}
    for k, spec in enumerate(specs):
        p = f"probes[{k}]"
        if "point" not in spec:
            raise SceneError(f"{p}.point: missing required key")
        point = np.asarray(spec["point"], dtype=float) if isinstance(spec["point"], list) else None
        if point is None or point.shape != (3,) or not np.all(np.isfinite(point)):
            raise SceneError(
                f"{p}.point: expected a list of 3 finite numbers, got {spec['point']!r}"
            )
        method = spec.get("method", "fit")
        if method not in PROBE_METHODS:
            raise SceneError(f"{p}.method: expected one of {PROBE_METHODS}, got {method!r}")
        radius = spec.get("radius")
        if radius is not None and (
            isinstance(radius, bool) or not isinstance(radius, int | float) or radius <= 0
        ):
            raise SceneError(f"{p}.radius: must be a number > 0, got {radius!r}")
        name = str(spec.get("name", f"probe{k}"))
        if name in out:
            raise SceneError(f"{p}.name: {name!r} is used by another probe")
        out[name] = {"point": point, "method": method, "radius": radius}
    return out


def _check_loads(f: np.ndarray, held: Constraints) -> None:
    if np.any(f) and not np.any(f[~held.mask]) and not np.any(held.values):
        raise SceneError("loads: every load acts on held DOFs only, so nothing would move")


def reference_spec(spec: dict, geometry_kind: str) -> tuple[np.ndarray, float, float]:
    """The checked ``[reference]`` table: (center, radius, pressure)."""
    kind = spec.get("type")
    if kind not in REFERENCES:
        raise SceneError(f"reference.type: expected one of {REFERENCES}, got {kind!r}")
    if geometry_kind != "plate":
        raise SceneError("reference.type: clamped_circular_plate needs a plate geometry")
    c = np.asarray(spec.get("center", [0.0, 0.0]), float)
    R = float(spec["radius"]) if "radius" in spec else None
    P = float(spec["pressure"]) if "pressure" in spec else None
    if R is None or P is None:
        raise SceneError("reference: clamped_circular_plate needs 'radius' and 'pressure'")
    return c, R, P


def reference_errors(result: Result, spec: dict) -> dict[str, float]:
    """Compare the field with a closed-form reference (eq. 44 for a clamped plate)."""
    asm, mat = result.assembly, result.scene.material
    c, R, P = reference_spec(spec, asm.kind)
    r = np.hypot(asm.positions[:, 0] - c[0], asm.positions[:, 1] - c[1])
    w_ref = analytic.clamped_circular_plate(r, P, R, mat.E, mat.nu, asm.thickness)
    w0 = float(analytic.clamped_circular_plate(0.0, P, R, mat.E, mat.nu, asm.thickness))
    free = ~result.constraints.particles
    w = result.displacement[:, 2]
    centre = float(probe(asm, result.displacement, [c[0], c[1], 0.0], "fit")[2])
    err = (w - w_ref)[free] / w0
    return {
        "w_center": centre,
        "w_center_reference": w0,
        "rel_error_center": (centre - w0) / w0,
        "rms_rel_error": float(np.sqrt(np.mean(err**2))),
        "max_rel_error": float(np.max(np.abs(err))),
    }
