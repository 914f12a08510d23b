"""GAMG options on the distributed plate's bending subsystem, on 1 and 2 MPI ranks.

    python benchmarks/gamg_options.py                              # default sets, spacing 0.125
    python benchmarks/gamg_options.py --spacings 0.125 0.0625 --ranks 1 2
    python benchmarks/gamg_options.py --sets thr0 default thr0.02  # a subset, by name
    python benchmarks/gamg_options.py --list                       # the named option sets
    python benchmarks/gamg_options.py --worker S OUT SETS          # one mpirun (internal)

The scene is bench_distributed.py's (the clamped circular plate, counter-jittered
seeds, bending subsystem, tol 1e-8). For every option set the whole distributed run
is repeated with ``solver.options`` set to it (so geometry and assembly are rebuilt;
only setup, solve and iterations are reported). "default" is the backend's
DEFAULT_OPTIONS (``-pc_gamg_threshold 0.005`` since PETSc 3.18's 0 coarsens the plate
about 19x per level). Setup and solve are wall seconds between barriers, as
bench_distributed.py; peak_rss_mib is each rank's ru_maxrss so far, so within one
mpirun it only grows from set to set. Results: benchmarks/results/gamg_options.json.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "benchmarks" / "results" / "gamg_options.json"
TIMEOUT = 3600  # seconds, per mpirun

#: name -> PETSc options added to the backend's defaults (a key given here wins).
SETS = {
    "default": {},
    "thr0": {"pc_gamg_threshold": 0},
    "thr0.01": {"pc_gamg_threshold": 0.01},
    "thr0.02": {"pc_gamg_threshold": 0.02},
    "thr0.05": {"pc_gamg_threshold": 0.05},
    "thr0_nsmooths2": {"pc_gamg_threshold": 0, "pc_gamg_agg_nsmooths": 2},
    "thr0_coarse5000": {"pc_gamg_threshold": 0, "pc_gamg_coarse_eq_limit": 5000},
    "coarse5000": {"pc_gamg_coarse_eq_limit": 5000},
    "thr0_sym_graph": {"pc_gamg_threshold": 0, "pc_gamg_sym_graph": "true"},
    "thr0_reuse": {"pc_gamg_threshold": 0, "pc_gamg_reuse_interpolation": "true"},
    "thr0.02_smooth1": {"pc_gamg_threshold": 0.02, "mg_levels_ksp_max_it": 1},
}
DEFAULT_SETS = ("thr0", "default", "thr0.01", "thr0.02", "thr0_coarse5000", "thr0_sym_graph")


def worker(spacing: float, out: str, names: list[str]) -> None:
    sys.path.insert(0, str(REPO))
    sys.path.insert(0, str(REPO / "benchmarks"))
    from bench_distributed import TOL, scene_data

    from staticdem.parallel.comm import Comm
    from staticdem.parallel.domain import PieceDomain
    from staticdem.scene import load_scene, run
    from staticdem.solve.petsc import DEFAULT_OPTIONS, comm_world

    comm = Comm(comm_world())
    records = []
    for name in names:
        data = scene_data(spacing)
        data["solver"]["options"] = dict(SETS[name])
        summary = run(load_scene(data), domain=PieceDomain(comm)).summary()
        (sub,) = summary["subsystems"]
        seconds = summary["seconds"]
        records.append(
            {
                "set": name,
                "options": DEFAULT_OPTIONS | SETS[name],
                "ranks": comm.size,
                "spacing": spacing,
                "tol": TOL,
                "free_dofs": sub["free_dofs"],
                "iterations": sub["iterations"],
                "reason": sub["reason"],
                "residual": summary["residual"],
                "residual_floor": summary["residual_floor"],
                "w_centre": summary["probes"]["centre"]["uz"],
                "setup_s": seconds["setup"],
                "solve_s": seconds["solve"],
                "peak_rss_mib": [r["peak_rss_mib"] for r in summary["distributed"]["per_rank"]],
            }
        )
        if comm.rank == 0:
            print(json.dumps(records[-1]), flush=True)
    if comm.rank == 0:
        Path(out).write_text(json.dumps(records))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker", nargs=3, metavar=("SPACING", "OUT", "SETS"))
    parser.add_argument("--spacings", type=float, nargs="+", default=[0.125])
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--sets", nargs="+", default=list(DEFAULT_SETS), choices=sorted(SETS))
    parser.add_argument("--out", default=str(OUT))
    parser.add_argument("--list", action="store_true", help="print the option sets and exit")
    args = parser.parse_args()
    if args.list:
        for name, opts in SETS.items():
            print(f"{name:18s} {json.dumps(opts)}")
        return
    if args.worker:
        worker(float(args.worker[0]), args.worker[1], args.worker[2].split(","))
        return
    from _mpi import run_ranks  # this script's directory is on sys.path

    from staticdem.post.io import write_json

    per_run = run_ranks(
        __file__,
        args.spacings,
        args.ranks,
        args.out,
        TIMEOUT,
        extra_args=[",".join(args.sets)],
        echo=False,
    )
    write_json(args.out, {"runs": [record for records in per_run for record in records]})


if __name__ == "__main__":
    main()
