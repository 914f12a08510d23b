"""Distributed assembly and solve (staticdem.distributed) on 1 and 2 MPI ranks.

    python benchmarks/bench_distributed.py                      # drives mpirun -n 1 and -n 2
    python benchmarks/bench_distributed.py --spacings 0.25 0.125 0.0625
    python benchmarks/bench_distributed.py --worker S OUT       # one run (under mpirun)

The scene is the clamped circular plate of cases/clamped_circular_plate.toml (R = 10
clamped on a 22 m square, h = 0.1, nu = 0.25) with what the distributed path can
make piecewise: counter-jittered lattice seeds (jitter 0.25), no Lloyd, no conforming
ring. Every rank builds only its piece (owned tiles + halo), so the per-rank figures
(geometry, assembly, peak RSS, halo) are the point; setup (matrix insertion + GAMG)
and solve are the slowest rank's, between barriers. Results:
benchmarks/results/distributed.json.
"""

from __future__ import annotations

import json
import resource
import sys
import time
from pathlib import Path

import _mpi as mpi

REPO = Path(__file__).resolve().parents[1]
SPACINGS = (0.25, 0.125)
TOL = 1e-8
OUT = REPO / "benchmarks" / "results" / "distributed.json"
TIMEOUT = 3600  # seconds, per mpirun


def scene_data(spacing: float) -> dict:
    """The clamped circular plate, seeded so that a rank can make its own seeds."""
    return {
        "title": f"clamped_plate_{spacing:g}",
        "geometry": {
            "kind": "plate",
            "size": [22.0, 22.0],
            "thickness": 0.1,
            "seeds": {"method": "jittered", "spacing": spacing, "jitter": 0.25, "rng": "counter"},
        },
        "material": {"E": 1.0e7, "nu": 0.25},
        "effects": {"include": "all"},
        "supports": [{"kind": "clamped", "outside_circle": {"center": [0.0, 0.0], "radius": 10.0}}],
        "loads": [{"type": "pressure", "value": 5.685856432e-4}],
        "solver": {"method": "petsc", "tol": TOL, "maxiter": 5000, "distributed": True},
        "probes": [{"name": "centre", "point": [0.0, 0.0, 0.0]}],
    }


def worker(spacing: float, out: str) -> None:
    sys.path.insert(0, str(REPO))
    from staticdem.parallel.comm import Comm
    from staticdem.parallel.domain import PieceDomain
    from staticdem.scene import load_scene, run
    from staticdem.solve.petsc import comm_world

    base_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    comm = Comm(comm_world())
    t0 = time.perf_counter()
    result = run(load_scene(scene_data(spacing)), domain=PieceDomain(comm))
    total = time.perf_counter() - t0
    summary = result.summary()
    if comm.rank == 0:
        (sub,) = summary["subsystems"]
        per_rank = summary["distributed"]["per_rank"]
        for r in per_rank:
            r["halo_particles"] = r["local_particles"] - r["owned"]
        Path(out).write_text(
            json.dumps(
                {
                    "ranks": comm.size,
                    "spacing": spacing,
                    "n_particles": summary["n_particles"],
                    "free_dofs": sub["free_dofs"],
                    "matrix_rows": sub["matrix_rows"],
                    "nnz": sub["nnz"],
                    "iterations": sub["iterations"],
                    "reason": sub["reason"],
                    "residual": summary["residual"],
                    "residual_floor": summary["residual_floor"],
                    "w_centre": summary["probes"]["centre"]["uz"],
                    "seconds": {**summary["seconds"], "total": total},
                    "rank0_rss_before_run_mib": base_rss,
                    "per_rank": per_rank,
                }
            )
        )


def main() -> None:
    mpi.main(__file__, __doc__, worker, SPACINGS, OUT, TOL, TIMEOUT)


if __name__ == "__main__":
    main()
