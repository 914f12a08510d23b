"""Scenes with a ``[dynamics]`` table: settings, the run loop, outputs and the CLI.

>>> from staticdem.scene import load_scene
>>> from staticdem.dynamics import run_dynamics
>>> result = run_dynamics(load_scene("cases/plate_vibration_dynamics.toml"), "out")  # doctest: +SKIP

The table's keys are documented in ``docs/dynamics.md``.
"""

from __future__ import annotations

import argparse
import copy
import csv
import dataclasses
import io as _io
import math
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..assembly import DOF_NAMES, stiffness
from ..builders import build_geometry
from ..effects import Options
from ..errors import SceneError, SolverError
from ..geometry import Assembly
from ..post import probe
from ..scene import effect_options
from ..supports import REGION_KEYS, Constraints, constraints, load_vector, select, tables
from .inertia import Inertia, cell_inertia
from .integrate import LinearIntegrator, NonlinearIntegrator
from .timestep import BOUNDS, omega_max, stable_dt

MODES = ("nonlinear", "linear")
INITIAL_STATES = ("rest", "static")
LOAD_SHAPES = ("constant", "ramp", "smooth_ramp", "pulse", "sine", "table")
DEFAULT_CFL = 0.8
DEFAULT_SERIES_ROWS = 2000
DEFAULT_FRAMES = 20
FINITE_CHECK_EVERY = 50


# ---------------------------------------------------------------- settings


def _number(table: dict, key: str, default=None, *, positive=False, integer=False):
    if key not in table:
        return default
    v = table[key]
    ok = not isinstance(v, bool) and isinstance(v, int | float) and math.isfinite(v)
    if integer:
        ok = ok and float(v).is_integer()
    if not ok or (positive and v <= 0):
        what = "an integer" if integer else "a finite number"
        raise SceneError(f"dynamics.{key}: expected {what}{' > 0' if positive else ''}, got {v!r}")
    return int(v) if integer else float(v)


def _choice(table: dict, key: str, choices, default: str) -> str:
    v = table.get(key, default)
    if v not in choices:
        raise SceneError(f"dynamics.{key}: expected one of {choices}, got {v!r}")
    return v


@dataclass(frozen=True)
class LoadHistory:
    """lambda(t), the factor on every [[loads]] entry and on prescribed support values.

    shape: "constant" (1), "ramp" (t/time, then 1), "smooth_ramp" (half a cosine over
    ``time``, then 1), "pulse" (1 up to ``time``, then 0: ``time = 0`` releases the
    load after the first step), "sine" (sin(2 pi t/time)), "table" (piecewise linear
    through ``table = [[t, factor], ...]``, constant beyond its ends).
    """

    shape: str = "constant"
    time: float | None = None
    table: tuple[tuple[float, float], ...] | None = None
    follower: bool = False

    @classmethod
    def from_table(cls, spec: dict) -> LoadHistory:
        if not isinstance(spec, dict):
            raise SceneError(f"dynamics.load: expected a table, got {spec!r}")
        shape = spec.get("shape", "constant")
        if shape not in LOAD_SHAPES:
            raise SceneError(f"dynamics.load.shape: expected one of {LOAD_SHAPES}, got {shape!r}")
        follower = spec.get("follower", False)
        if not isinstance(follower, bool):
            raise SceneError(f"dynamics.load.follower: expected true or false, got {follower!r}")
        t = spec.get("time")
        if shape in ("ramp", "smooth_ramp", "pulse", "sine"):
            if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t):
                raise SceneError(f"dynamics.load.time: the {shape!r} shape needs a time, got {t!r}")
            if t < 0 or (t == 0 and shape != "pulse"):
                raise SceneError(f"dynamics.load.time: must be > 0, got {t!r}")
            t = float(t)
        table = None
        if shape == "table":
            try:
                arr = np.asarray(spec.get("table"), float)
            except (TypeError, ValueError):
                arr = np.zeros((0,))
            if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) < 1 or not np.all(np.isfinite(arr)):
                raise SceneError("dynamics.load.table: expected a list of [time, factor] pairs")
            if np.any(np.diff(arr[:, 0]) <= 0):
                raise SceneError("dynamics.load.table: the times must increase strictly")
            table = tuple(map(tuple, arr.tolist()))
        return cls(shape, t, table, follower)

    def __call__(self, t: float) -> float:
        s, T = self.shape, self.time
        if s == "constant":
            return 1.0
        if s == "ramp":
            return min(t / T, 1.0)
        if s == "smooth_ramp":
            return 0.5 * (1.0 - math.cos(math.pi * t / T)) if t < T else 1.0
        if s == "pulse":
            return 1.0 if t <= T * (1 + 1e-12) else 0.0
        if s == "sine":
            return math.sin(2.0 * math.pi * t / T)
        arr = np.asarray(self.table)
        return float(np.interp(t, arr[:, 0], arr[:, 1]))


@dataclass(frozen=True)
class DynamicsSettings:
    """The validated ``[dynamics]`` table."""

    mode: str = "nonlinear"
    duration: float | None = None
    steps: int | None = None
    dt: float | None = None
    cfl: float = DEFAULT_CFL
    dt_bound: str = "lanczos"
    damping: float | str = 0.0
    stop_tol: float | None = None
    initial_state: str = "rest"
    initial_velocity: tuple = ()
    load: LoadHistory = field(default_factory=LoadHistory)
    series_every: int | None = None
    output_every: int | None = None

    @classmethod
    def from_table(cls, spec: dict | None) -> DynamicsSettings:
        spec = {} if spec is None else spec
        if not isinstance(spec, dict):
            raise SceneError(f"dynamics: expected a table, got {type(spec).__name__}")
        damping = spec.get("damping", 0.0)
        if damping != "auto":
            damping = _number(spec, "damping", 0.0)
            if damping < 0:
                raise SceneError(f"dynamics.damping: must be >= 0 or 'auto', got {damping!r}")
        cfl = _number(spec, "cfl", DEFAULT_CFL, positive=True)
        if cfl > 1:
            raise SceneError(f"dynamics.cfl: must be in (0, 1], got {cfl!r}")
        stop = _number(spec, "stop_tol", None, positive=True)
        if stop is not None and stop >= 1:
            raise SceneError(f"dynamics.stop_tol: must be in (0, 1), got {stop!r}")
        iv = spec.get("initial_velocity", [])
        if not isinstance(iv, list):
            raise SceneError("dynamics.initial_velocity: expected a list of tables")
        out_every = _number(spec, "output_every", None, integer=True)
        if out_every is not None and out_every < 0:
            raise SceneError(f"dynamics.output_every: must be >= 0, got {out_every!r}")
        settings = cls(
            mode=_choice(spec, "mode", MODES, "nonlinear"),
            duration=_number(spec, "duration", None, positive=True),
            steps=_number(spec, "steps", None, positive=True, integer=True),
            dt=_number(spec, "dt", None, positive=True),
            cfl=cfl,
            dt_bound=_choice(spec, "dt_bound", BOUNDS, "lanczos"),
            damping=damping,
            stop_tol=stop,
            initial_state=_choice(spec, "initial_state", INITIAL_STATES, "rest"),
            initial_velocity=tuple(iv),
            load=LoadHistory.from_table(spec.get("load", {})),
            series_every=_number(spec, "series_every", None, positive=True, integer=True),
            output_every=out_every,
        )
        if settings.duration is None and settings.steps is None:
            raise SceneError("dynamics: give duration (s) or steps, the length of the run")
        if settings.duration is not None and settings.steps is not None:
            raise SceneError("dynamics: give duration or steps, not both")
        return settings


# ---------------------------------------------------------------- the problem


@dataclass
class Problem:
    """A scene's assembly, supports, loads and stiffness, ready for time stepping."""

    asm: Assembly
    held: Constraints
    load: np.ndarray
    options: Options
    inertia: Inertia
    K: object
    omega_max: float


def build_problem(scene, settings: DynamicsSettings, assembly: Assembly | None = None) -> Problem:
    data = scene.data
    asm = assembly if assembly is not None else build_geometry(data["geometry"])
    held = constraints(asm, data.get("supports", []))
    f = load_vector(asm, data.get("loads", []), scene.material.density)
    opts = effect_options(scene, held)
    K = stiffness(asm, scene.material, scene.effects, opts)
    inertia = cell_inertia(asm, scene.material.density)
    w = omega_max(K, inertia.blocks(), held.mask.reshape(-1, 6), settings.dt_bound)
    return Problem(asm, held, f, opts, inertia, K, w)


def initial_velocity(asm: Assembly, specs) -> np.ndarray:
    """(N, 6) generator velocities and angular velocities from [[dynamics.initial_velocity]]."""
    v = np.zeros((asm.n_particles, 6))
    for path, spec in tables(specs, "dynamics.initial_velocity"):
        region = {r: spec[r] for r in REGION_KEYS if r in spec}
        sel = select(asm, region, path) if region else np.ones(asm.n_particles, bool)
        for key, cols in (("velocity", slice(0, 3)), ("angular_velocity", slice(3, 6))):
            if key in spec:
                try:
                    value = np.asarray(spec[key], float)
                except (TypeError, ValueError):
                    value = np.zeros(0)
                if value.shape != (3,) or not np.all(np.isfinite(value)):
                    raise SceneError(f"{path}.{key}: expected a list of 3 finite numbers")
                v[sel, cols] = value
    return v


def make_integrator(
    scene,
    problem: Problem,
    settings: DynamicsSettings,
    dt: float,
    u0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
):
    """The integrator of ``settings.mode`` for a built problem."""
    p = problem
    common = dict(
        held_mask=p.held.mask,
        held_values=p.held.values,
        load=p.load,
        load_factor=settings.load,
        dt=dt,
        damping=settings.damping,
        initial_displacement=u0,
        initial_velocity=v0,
    )
    if settings.mode == "linear":
        if settings.load.follower:
            raise SceneError("dynamics.load.follower: a follower load needs mode = 'nonlinear'")
        return LinearIntegrator(p.asm, p.K, p.inertia, **common)
    return NonlinearIntegrator(
        p.asm,
        scene.material,
        scene.effects,
        p.options,
        p.inertia,
        follower=settings.load.follower,
        **common,
    )


# ---------------------------------------------------------------- progress


class Progress:
    """A progress bar with the estimated time left, on a stream or through ``log``."""

    def __init__(self, total: int, stream=None, log: Callable[[str], None] | None = None):
        self.total, self.stream, self.log = max(total, 1), stream, log
        self.start = time.perf_counter()
        self.last = -1.0
        self.tty = bool(stream is not None and getattr(stream, "isatty", lambda: False)())
        self.next_fraction = 0.1

    def line(self, step: int, t: float) -> str:
        elapsed = time.perf_counter() - self.start
        frac = min(step / self.total, 1.0)
        eta = elapsed * (1 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        return (
            f"[{bar}] {100 * frac:5.1f}%  step {step}/{self.total}  t = {t:.4g} s  "
            f"elapsed {elapsed:.1f} s  left {eta:.1f} s"
        )

    def update(self, step: int, t: float, force: bool = False) -> None:
        now = time.perf_counter()
        frac = step / self.total
        if self.stream is not None and (force or now - self.last >= (0.2 if self.tty else 5.0)):
            self.last = now
            end = "\r" if self.tty and not force else "\n"
            print(self.line(step, t), end=end, file=self.stream, flush=True)
        if self.log is not None and (force or frac >= self.next_fraction):
            self.next_fraction = math.floor(frac * 10 + 1) / 10
            self.log(self.line(step, t))


# ---------------------------------------------------------------- the run


@dataclass
class DynamicsResult:
    """What a dynamics run produced: the final fields, the time series, timings."""

    scene: object
    assembly: Assembly
    settings: DynamicsSettings
    displacement: np.ndarray  # (N, 6): ux uy uz and the rotation vector
    velocity: np.ndarray  # (N, 6): generator velocity and angular velocity
    series: dict[str, np.ndarray]
    dt: float
    omega_max: float
    steps: int
    time: float
    converged: bool | None
    residual: float
    timings: dict[str, float]
    probes: dict[str, dict[str, float]] = field(default_factory=dict)
    files: list[str] = field(default_factory=list)

    def summary(self) -> dict:
        """The JSON-ready summary written to ``dynamics.json``."""
        s = self.series
        total = s["total"]
        scale = max(
            float(np.max(np.abs(s["kinetic"] + s["potential"]))),
            float(np.max(np.abs(s["external_work"]))),
            float(np.max(np.abs(s["damping_loss"]))),
            1e-300,
        )
        settings = asdict(self.settings)
        settings["initial_velocity"] = list(self.settings.initial_velocity)
        return {
            "scene": getattr(self.scene, "name", "scene"),
            "kind": self.assembly.kind,
            "n_particles": self.assembly.n_particles,
            "n_links": self.assembly.n_links,
            "settings": settings,
            "dt": self.dt,
            "omega_max": self.omega_max,
            "stable_dt": 2.0 / self.omega_max,
            "steps": self.steps,
            "time": self.time,
            "converged": self.converged,
            "residual": self.residual,
            "energy": {
                key: float(s[key][-1])
                for key in ("kinetic", "potential", "external_work", "damping_loss", "total")
            },
            # max |total - total(0)| over the series, relative to the largest energy term
            "energy_balance_error": float(np.max(np.abs(total - total[0]))) / scale,
            "seconds": self.timings,
            "steps_per_second": self.steps / max(self.timings.get("run", 0.0), 1e-12),
            "probes": self.probes,
            "files": self.files,
        }


def n_steps(settings: DynamicsSettings, dt: float) -> int:
    if settings.steps is not None:
        return settings.steps
    return max(1, math.ceil(settings.duration / dt * (1 - 1e-12)))


def run_dynamics(
    scene,
    out_dir: str | Path | None = None,
    log: Callable[[str], None] | None = None,
    *,
    progress=None,
    assembly: Assembly | None = None,
    initial_displacement: np.ndarray | None = None,
    initial_velocity_field: np.ndarray | None = None,
) -> DynamicsResult:
    """Run the scene's ``[dynamics]`` table; write its outputs to ``out_dir`` if given.

    Parameters
    ----------
    scene : staticdem.scene.Scene
    out_dir : folder for ``series.csv``, ``dynamics.json``, ``fields.npz`` and the VTU
        series (``frames/*.vtu`` indexed by ``dynamics.pvd``).
    log : called with progress and stage messages.
    progress : a stream for a progress bar (e.g. ``sys.stderr``), or None.
    assembly : an already built assembly of the scene's [geometry].
    initial_displacement, initial_velocity_field : (N, 6) arrays that replace the
        scene's initial state and initial velocities.
    """
    say = log or (lambda _m: None)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    settings = DynamicsSettings.from_table(scene.data.get("dynamics"))
    problem = build_problem(scene, settings, assembly)
    asm = problem.asm
    stable = 2.0 / problem.omega_max
    if settings.dt is not None:
        if settings.dt > stable:
            raise SceneError(
                f"dynamics.dt: {settings.dt:g} s is above the stable step 2/omega_max = "
                f"{stable:.4g} s ({settings.dt_bound}); lower it or give cfl instead"
            )
        dt = settings.dt
    else:
        dt = stable_dt(problem.omega_max, settings.cfl)
    say(
        f"{asm.n_particles} particles, omega_max = {problem.omega_max:.5g} rad/s "
        f"({settings.dt_bound}), dt = {dt:.4g} s ({dt / stable:.2f} of the stable step)"
    )
    u0 = initial_displacement
    if u0 is None and settings.initial_state == "static":
        from ..scene import run as static_run

        say("initial state: the static solution of the loads")
        u0 = static_run(scene, assembly=asm).displacement
    v0 = initial_velocity_field
    if v0 is None:
        v0 = initial_velocity(asm, settings.initial_velocity)
    integ = make_integrator(scene, problem, settings, dt, u0, v0)
    timings["setup"] = time.perf_counter() - t0

    total = n_steps(settings, dt)
    series_every = settings.series_every or max(1, total // DEFAULT_SERIES_ROWS)
    frame_every = settings.output_every
    if frame_every is None:
        frame_every = max(1, total // DEFAULT_FRAMES)
    frames: list[tuple[float, np.ndarray, np.ndarray]] = []
    write_frames = out_dir is not None and frame_every > 0
    probes = list(scene.data.get("probes", []))
    rows: list[list[float]] = []
    columns = series_columns(probes)

    def record() -> None:
        e = integ.energies()
        row = [
            integ.steps,
            integ.t,
            settings.load(integ.t),
            e["kinetic"],
            e["potential"],
            e["external_work"],
            e["damping_loss"],
            e["total"],
            integ.residual(),
            integ.alpha,
        ]
        if probes:
            row += probe_values(asm, integ.displacement(), probes)
        rows.append(row)

    def frame() -> None:
        frames.append((integ.t, integ.displacement(), integ.velocity()))

    bar = Progress(total, progress, log if progress is None else None)
    record()
    if write_frames:
        frame()
    converged = None if settings.stop_tol is None else False
    t1 = time.perf_counter()
    for _ in range(total):
        integ.step()
        k = integ.steps
        stop = False
        if settings.stop_tol is not None and integ.residual() <= settings.stop_tol:
            converged = stop = True
        if k % FINITE_CHECK_EVERY == 0 and not np.isfinite(integ.kinetic()):
            raise SolverError(
                f"dynamics: the motion became non-finite at step {k} (t = {integ.t:.4g} s); "
                "the time step is too large for this motion"
            )
        if k % series_every == 0 or stop or k == total:
            record()
        if write_frames and (k % frame_every == 0 or stop or k == total):
            frame()
        if progress is not None or log is not None:
            bar.update(k, integ.t)
        if stop:
            break
    timings["run"] = time.perf_counter() - t1
    bar.update(integ.steps, integ.t, force=True)
    series = {name: np.array([r[i] for r in rows]) for i, name in enumerate(columns)}
    u = integ.displacement()
    result = DynamicsResult(
        scene=scene,
        assembly=asm,
        settings=settings,
        displacement=u,
        velocity=integ.velocity(),
        series=series,
        dt=dt,
        omega_max=problem.omega_max,
        steps=integ.steps,
        time=integ.t,
        converged=converged,
        residual=integ.residual(),
        timings=timings,
    )
    for k, spec in enumerate(probes):
        name = str(spec.get("name", f"probe{k}"))
        value = probe(asm, u, spec["point"], spec.get("method", "fit"), spec.get("radius"))
        result.probes[name] = dict(zip(DOF_NAMES, map(float, value), strict=True))
    if out_dir is not None:
        t2 = time.perf_counter()
        say(f"writing outputs to {out_dir}")
        result.files = write_outputs(Path(out_dir), result, problem.held, frames)
        timings["output"] = time.perf_counter() - t2
    return result


def series_columns(probes: list) -> list[str]:
    cols = [
        "step",
        "time",
        "load_factor",
        "kinetic",
        "potential",
        "external_work",
        "damping_loss",
        "total",
        "residual",
        "damping",
    ]
    for k, spec in enumerate(probes):
        if not isinstance(spec, dict) or "point" not in spec:
            raise SceneError(f"probes[{k}].point: missing required key")
        name = str(spec.get("name", f"probe{k}"))
        cols += [f"{name}.{d}" for d in DOF_NAMES]
    return cols


def probe_values(asm: Assembly, u: np.ndarray, probes: list) -> list[float]:
    out: list[float] = []
    for spec in probes:
        value = probe(asm, u, spec["point"], spec.get("method", "fit"), spec.get("radius"))
        out += [float(x) for x in value]
    return out


# ---------------------------------------------------------------- outputs


def write_outputs(out: Path, result: DynamicsResult, held: Constraints, frames) -> list[str]:
    """series.csv, fields.npz, the VTU series with its .pvd index, and dynamics.json."""
    from ..io import atomic_write, write_json, write_npz, write_vtu

    out.mkdir(parents=True, exist_ok=True)
    files = []
    text = _io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    names = list(result.series)
    writer.writerow(names)
    for i in range(len(result.series["step"])):
        writer.writerow(
            [
                int(result.series[n][i]) if n == "step" else repr(float(result.series[n][i]))
                for n in names
            ]
        )
    atomic_write(out / "series.csv", lambda fh: fh.write(text.getvalue()), mode="w")
    files.append("series.csv")
    write_npz(
        out / "fields.npz",
        positions=result.assembly.positions,
        displacement=result.displacement,
        velocity=result.velocity,
        supported=held.particles,
    )
    files.append("fields.npz")
    if frames:
        (out / "frames").mkdir(exist_ok=True)
        supported = held.particles.astype(float)
        entries = []
        for k, (t, u, v) in enumerate(frames):
            name = f"frames/frame_{k:06d}.vtu"
            write_vtu(
                out / name,
                result.assembly,
                {
                    "displacement": u[:, :3],
                    "rotation": u[:, 3:],
                    "velocity": v[:, :3],
                    "angular_velocity": v[:, 3:],
                    "supported": supported,
                },
            )
            entries.append(f'    <DataSet timestep="{t!r}" group="" part="0" file="{name}"/>')
        pvd = (
            '<?xml version="1.0"?>\n'
            '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
            "  <Collection>\n" + "\n".join(entries) + "\n  </Collection>\n</VTKFile>\n"
        )
        atomic_write(out / "dynamics.pvd", lambda fh: fh.write(pvd), mode="w")
        files += ["dynamics.pvd", f"frames/ ({len(frames)} VTU files)"]
    files.append("dynamics.json")
    write_json(out / "dynamics.json", result.summary())
    return files


# ---------------------------------------------------------------- command line


def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The arguments of ``staticdem dynamics`` (for wiring into another parser)."""
    p.add_argument("scene", help="scene TOML file with a [dynamics] table")
    p.add_argument("--out", required=True, type=Path, help="output folder")
    p.add_argument("--mode", choices=MODES, help="override dynamics.mode")
    p.add_argument("--duration", type=float, help="override dynamics.duration (s)")
    p.add_argument("--steps", type=int, help="override dynamics.steps")
    p.add_argument("--dt", type=float, help="override dynamics.dt (s)")
    p.add_argument("--cfl", type=float, help="override dynamics.cfl")
    p.add_argument("--damping", help="override dynamics.damping (1/s, or 'auto')")
    p.add_argument("--stop-tol", type=float, help="override dynamics.stop_tol")
    p.add_argument("--output-every", type=int, help="VTU frame every N steps (0: none)")
    p.add_argument("--series-every", type=int, help="time-series row every N steps")
    p.add_argument("--quiet", action="store_true", help="no progress bar or messages")
    return p


def parser() -> argparse.ArgumentParser:
    return add_arguments(
        argparse.ArgumentParser(
            prog="staticdem dynamics", description="explicit dynamics of a scene"
        )
    )


def _overrides(args) -> dict:
    out = {}
    for key in (
        "mode",
        "duration",
        "steps",
        "dt",
        "cfl",
        "stop_tol",
        "output_every",
        "series_every",
    ):
        value = getattr(args, key, None)
        if value is not None:
            out[key] = value
    damping = getattr(args, "damping", None)
    if damping is not None:
        if damping == "auto":
            out["damping"] = "auto"
        else:
            try:
                out["damping"] = float(damping)
            except ValueError:
                raise SceneError(
                    f"--damping: expected a number or 'auto', got {damping!r}"
                ) from None
    return out


def cli(args) -> int:
    """``staticdem dynamics SCENE --out DIR [...]``: run and write the outputs.

    ``args`` is an argparse namespace with the arguments of :func:`add_arguments`,
    or a list of command-line strings. Returns the exit code (expected failures
    raise :class:`~staticdem.errors.StaticDemError`, which ``staticdem.cli.main``
    turns into one line and exit code 2).
    """
    from ..scene import load_scene

    if args is None or isinstance(args, list | tuple):
        args = parser().parse_args(list(args or []))
    quiet = bool(getattr(args, "quiet", False))
    start = time.perf_counter()

    def say(msg: str) -> None:
        if not quiet:
            print(f"[{time.perf_counter() - start:7.2f} s] {msg}", file=sys.stderr, flush=True)

    scene = load_scene(args.scene)
    over = _overrides(args)
    if over:
        data = copy.deepcopy(scene.data)
        table = data.setdefault("dynamics", {})
        if "steps" in over:
            table.pop("duration", None)
        if "duration" in over:
            table.pop("steps", None)
        table.update(over)
        scene = dataclasses.replace(scene, data=data)
    result = run_dynamics(scene, args.out, say, progress=None if quiet else sys.stderr)
    print(report(result.summary()))
    return 0


def report(summary: dict) -> str:
    """A few lines for the terminal."""
    e = summary["energy"]
    lines = [
        f"{summary['scene']}: {summary['n_particles']} particles, {summary['settings']['mode']} "
        f"dynamics, {summary['steps']} steps of dt = {summary['dt']:.4g} s "
        f"(stable {summary['stable_dt']:.4g} s), t = {summary['time']:.5g} s",
        f"{summary['steps_per_second']:.1f} steps/s; energy: kinetic {e['kinetic']:.4e}, "
        f"potential {e['potential']:.4e}, work {e['external_work']:.4e}, "
        f"damping {e['damping_loss']:.4e}; balance error {summary['energy_balance_error']:.2e}",
        f"residual {summary['residual']:.3e}"
        + ("" if summary["converged"] is None else f", converged: {summary['converged']}"),
    ]
    for name, value in summary["probes"].items():
        lines.append(f"probe {name}: " + "  ".join(f"{k} = {v:.6e}" for k, v in value.items()))
    if summary["files"]:
        lines.append("wrote " + ", ".join(summary["files"]))
    return "\n".join(lines)
