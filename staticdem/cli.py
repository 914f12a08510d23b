"""The ``staticdem`` command: ``mesh``, ``run`` and ``table1``.

Every expected failure is one line on stderr and exit code 2; outputs are written
only after the work succeeded, each file atomically.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from .errors import StaticDemError
from .solve import SOLVERS

DEFAULT_PLATE = {
    "kind": "plate",
    "size": [22.0, 22.0],
    "thickness": 0.25,
    "seeds": {
        "method": "jittered",
        "spacing": 0.5,
        "jitter": 0.25,
        "seed": 0,
        "lloyd": 10,
        "rings": [{"radius": 10.0, "inner": 2, "outer": 1}],
    },
}


def _log(quiet: bool):
    start = time.perf_counter()

    def say(msg: str) -> None:
        if not quiet:
            print(f"[{time.perf_counter() - start:7.2f} s] {msg}", file=sys.stderr, flush=True)

    return say


def positive_float(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not np.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return value


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="staticdem", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    m = sub.add_parser(
        "mesh", help="build an assembly; write its statistics, VTU files and a picture"
    )
    m.add_argument(
        "scene",
        nargs="?",
        help="a scene TOML (its [geometry] and [[supports]] are used); "
        "without one, the options below build a plate (default: the Table 1 plate)",
    )
    m.add_argument("--out", required=True, type=Path, help="output folder")
    m.add_argument("--kind", choices=("plate", "block"), default="plate")
    m.add_argument(
        "--size",
        type=positive_float,
        nargs="+",
        metavar="L",
        help="side lengths (2 for a plate, 3 for a block)",
    )
    m.add_argument("--thickness", type=positive_float, help="plate thickness h")
    m.add_argument("--spacing", type=positive_float, help="mean seed spacing")
    m.add_argument("--method", choices=("lattice", "jittered", "poisson"))
    m.add_argument("--jitter", type=float, help="jitter amplitude, as a fraction of the spacing")
    m.add_argument("--lloyd", type=int, help="Lloyd iterations (plates)")
    m.add_argument("--seed", type=int, help="random seed")
    m.add_argument(
        "--ring",
        type=positive_float,
        metavar="R",
        help="conforming rings of seeds on r = R (plates)",
    )
    m.add_argument("--quiet", action="store_true")

    r = sub.add_parser(
        "run", help="solve a scene; write summary.json, fields.npz and particles.vtu"
    )
    r.add_argument("scene", help="scene TOML file")
    r.add_argument("--out", required=True, type=Path, help="output folder")
    r.add_argument("--solver", choices=SOLVERS, help="override [solver].method")
    r.add_argument("--quiet", action="store_true")

    from . import dynamics

    d = sub.add_parser(
        "dynamics", help="explicit dynamics or dynamic relaxation of a scene (docs/dynamics.md)"
    )
    dynamics.add_arguments(d)

    from . import converge

    c = sub.add_parser(
        "converge",
        help="refinement / mesh / solver sweep against the analytical solution (docs/accuracy.md)",
    )
    converge.add_arguments(c)

    t = sub.add_parser("table1", help="reproduce the paper's Table 1 (clamped circular plate)")
    t.add_argument("--seed", type=int, nargs="+", default=[0], help="mesh random seed(s)")
    t.add_argument("--solver", choices=("direct", "amg"), default="direct")
    t.add_argument("--plot", type=Path, help="write the deflection profiles (PNG)")
    t.add_argument("--json", type=Path, help="write the results (JSON)")
    t.add_argument("--quiet", action="store_true")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except StaticDemError as exc:
        print(f"staticdem: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("staticdem: interrupted; earlier outputs are untouched", file=sys.stderr)
        return 130


def _mesh_spec(args) -> dict:
    if args.kind == "block":
        spec = {
            "kind": "block",
            "size": args.size or [1.0, 1.0, 1.0],
            "seeds": {"method": args.method or "jittered", "spacing": args.spacing or 0.1},
        }
    else:
        spec = {**DEFAULT_PLATE, "seeds": dict(DEFAULT_PLATE["seeds"])}
        if args.size:
            spec["size"] = args.size
        if args.thickness:
            spec["thickness"] = args.thickness
        if args.spacing:
            spec["seeds"]["spacing"] = args.spacing
        if args.ring:
            spec["seeds"]["rings"] = [{"radius": args.ring, "inner": 2, "outer": 1}]
        elif args.size:
            spec["seeds"].pop("rings")
        if args.lloyd is not None:
            spec["seeds"]["lloyd"] = args.lloyd
    for key in ("method", "jitter", "seed"):
        if getattr(args, key) is not None:
            spec["seeds"][key] = getattr(args, key)
    return spec


def cmd_mesh(args) -> int:
    from .builders import build_geometry
    from .io import write_json, write_links_vtu, write_vtu
    from .plotting import plot_plate
    from .scene import SCHEMA, check_keys
    from .stats import format_statistics, mesh_statistics
    from .supports import constraints

    say = _log(args.quiet)
    supports = []
    if args.scene:
        from .scene import load_scene

        scene = load_scene(args.scene)
        spec, supports = scene.data["geometry"], scene.data.get("supports", [])
    else:
        spec = _mesh_spec(args)
        check_keys({"geometry": spec}, SCHEMA)
        rings = spec.get("seeds", {}).get("rings", [])
        if rings:  # the default plate is clamped on its conforming ring, as in Table 1
            supports = [{"kind": "clamped", "outside_circle": {"radius": rings[0]["radius"]}}]
    say("building the assembly")
    asm = build_geometry(spec)
    stats = mesh_statistics(asm)
    held = constraints(asm, supports).particles if supports else None
    args.out.mkdir(parents=True, exist_ok=True)
    write_json(args.out / "mesh.json", {"geometry": spec, "statistics": stats})
    extra = {"supported": held.astype(float)} if held is not None else None
    write_vtu(args.out / "particles.vtu", asm, extra)
    write_links_vtu(args.out / "links.vtu", asm)
    if asm.kind == "plate":
        plot_plate(asm, supported=held, path=args.out / "mesh.png", title="staticdem mesh")
    print(format_statistics(stats))
    print(
        f"wrote {args.out}/mesh.json, particles.vtu, links.vtu"
        + (", mesh.png" if asm.kind == "plate" else "")
    )
    return 0


def cmd_run(args) -> int:
    import dataclasses

    from .io import write_json, write_npz, write_vtu
    from .scene import load_scene, run

    say = _log(args.quiet)
    scene = load_scene(args.scene)
    if args.solver:
        scene = dataclasses.replace(
            scene, solver=dataclasses.replace(scene.solver, method=args.solver)
        )
    from .distributed import wants_distributed

    if wants_distributed(scene):  # petsc under MPI: each rank builds and writes its piece
        from . import distributed

        part = distributed.run(scene, say)
        say("writing outputs")
        part.write(args.out)
        if part.comm.rank == 0:
            print(_report(part.summary()))
            print(
                f"wrote {args.out}/summary.json, particles.pvtu and {part.comm.size} "
                "fields.rank*.npz and particles.rank*.vtu piece(s)"
            )
        return 0
    result = run(scene, say)
    if scene.solver.method == "petsc":
        from .petsc_backend import is_root

        if not is_root():  # under MPI every rank holds the answer; rank 0 writes it
            return 0
    args.out.mkdir(parents=True, exist_ok=True)
    say("writing outputs")
    summary = result.summary()
    write_npz(
        args.out / "fields.npz",
        positions=result.assembly.positions,
        displacement=result.displacement,
        supported=result.constraints.particles,
    )
    write_vtu(
        args.out / "particles.vtu",
        result.assembly,
        {
            "displacement": result.displacement[:, :3],
            "rotation": result.displacement[:, 3:],
            "supported": result.constraints.particles.astype(float),
        },
    )
    write_json(args.out / "summary.json", summary)
    print(_report(summary))
    return 0


def _report(summary: dict) -> str:
    lines = [
        f"{summary['scene']}: {summary['n_particles']} particles, {summary['n_links']} links, "
        f"{summary['n_dofs'] - summary['n_held_dofs']} free DOFs",
        *summary["simulated"],
        f"solver {summary['solver']['method']}: residual {summary['residual']:.2e}, "
        f"{summary['solver']['iterations']} iteration(s)",
        "time: " + ", ".join(f"{k} {v:.3f} s" for k, v in summary["seconds"].items()),
    ]
    for name, value in summary["probes"].items():
        lines.append(f"probe {name}: " + "  ".join(f"{k} = {v:.6e}" for k, v in value.items()))
    if summary["reference"]:
        ref = summary["reference"]
        lines.append(
            f"reference: w_center {ref['w_center']:.6e} vs {ref['w_center_reference']:.6e} "
            f"({100 * ref['rel_error_center']:+.3f} %), field RMS error {100 * ref['rms_rel_error']:.3f} %"
        )
    return "\n".join(lines)


def cmd_table1(args) -> int:
    from .io import write_json
    from .table1 import format_table, plot_profiles, run_table

    say = _log(args.quiet)
    for target in (args.plot, args.json):
        if target is not None:
            target.parent.mkdir(parents=True, exist_ok=True)
    reports = []
    for seed in args.seed:
        say(f"mesh seed {seed}")
        report = run_table(seed, args.solver, log=say)
        print(format_table(report))
        reports.append(report)
    if args.plot:
        plot_profiles(reports[0], args.plot)
        print(f"wrote {args.plot}")
    if args.json:
        clean = [{k: v for k, v in r.items() if not k.startswith("_")} for r in reports]
        payload = (
            clean[0]
            if len(clean) == 1
            else {"cases": [c for r in clean for c in r["cases"]], "runs": clean}
        )
        write_json(args.json, payload)
        print(f"wrote {args.json}")
    return 0


def cmd_converge(args) -> int:
    from . import converge

    try:
        return converge.cli(args)
    except KeyboardInterrupt:
        print(
            "staticdem: interrupted; finished runs are recorded, rerun the same command to resume",
            file=sys.stderr,
        )
        return 130


def cmd_dynamics(args) -> int:
    from . import dynamics

    return dynamics.cli(args)


COMMANDS = {
    "mesh": cmd_mesh,
    "run": cmd_run,
    "converge": cmd_converge,
    "dynamics": cmd_dynamics,
    "table1": cmd_table1,
}


if __name__ == "__main__":
    sys.exit(main())
