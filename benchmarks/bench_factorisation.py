"""Time the direct solver's factorisations on a plate's bending K, at nu = 0, 0.3, 0.49.

Run from the repository root::

    .venv/bin/python benchmarks/bench_factorisation.py [--spacings 0.125] [--repeats 3]

The plate is Table 1's (R = 10 m clamped on a 22 m square, h = 0.1 m, conforming
rings on R), with jittered seeds and no Lloyd steps, at each ``--spacings``. Its
bending system is factorised, in one process and alternating, by:

- ``superlu-mmd``: SuperLU in symmetric mode, minimum degree on A^T + A (staticdem's
  SuperLU, ``solver.factorisation = "superlu"``);
- ``superlu-colamd``: SuperLU with its default column order;
- ``superlu-nd``: SuperLU on the matrix permuted by METIS nested dissection of the
  particle graph (pymetis; skipped where it is not installed);
- ``pardiso``: MKL's PARDISO Cholesky (pypardiso; skipped where it is not installed);
- ``cholmod``: SuiteSparse's CHOLMOD, supernodal, its default orderings
  (``sksparse.cholmod.cholesky``; scikit-sparse, built against libsuitesparse-dev);
- ``mumps``: MUMPS's serial Cholesky (SPD) through petsc4py, KSP PREONLY with PC
  CHOLESKY, ICNTL defaults (``scripts/install_petsc.sh``).

Each row gives the median factorisation time over ``--repeats``, the fill (L + U
entries for SuperLU, L's for CHOLMOD and MUMPS, none for PARDISO), and the relative
residual of one solve with a random load. CHOLMOD and MUMPS use the system's
libblas.so.3 (Debian's alternatives: reference BLAS, or OpenBLAS where installed).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl

DEFAULT_OUT = Path(__file__).resolve().parent / "results" / "factorisation.json"
NUS = (0.0, 0.3, 0.49)
# PARDISO last in each round: MKL, once loaded, lends its BLAS to libraries that bind
# theirs later, and CHOLMOD and MUMPS would then run on MKL's instead of libblas.so.3
METHODS = ("superlu-mmd", "superlu-colamd", "superlu-nd", "cholmod", "mumps", "pardiso")
NEEDS = {
    "superlu-nd": "pymetis",
    "pardiso": "pypardiso",
    "cholmod": "sksparse",
    "mumps": "petsc4py",
}


def bending_system(spacing: float, nu: float) -> tuple[sp.csr_matrix, np.ndarray]:
    """The Table 1 plate's bending K (free DOFs) and their global DOF numbers."""
    from staticdem.pipeline import build_problem, build_systems
    from staticdem.scene import load_scene
    from staticdem.studies import table1

    scene = table1.scene_dict(nu, 0.1, spacing=spacing, seeds={"lloyd": 0})
    systems, _ = build_systems(build_problem(load_scene(scene)))
    return sp.csr_matrix(systems[0].K), systems[0].dofs


def nested_dissection(K: sp.csr_matrix, dofs: np.ndarray) -> np.ndarray:
    """A DOF order from METIS nested dissection of the particle graph (pymetis)."""
    import pymetis

    _, particle = np.unique(dofs // 6, return_inverse=True)
    P = sp.csr_matrix((np.ones(len(particle)), (np.arange(len(particle)), particle)))
    graph = (P.T @ (abs(K) @ P)).tocsr()
    graph.setdiag(0)
    graph.eliminate_zeros()
    _, iperm = pymetis.nested_dissection(pymetis.CSRAdjacency(graph.indptr, graph.indices))
    return np.argsort(np.asarray(iperm)[particle], kind="stable")


def mumps(K: sp.csr_matrix):
    """(solve, fill) of MUMPS's Cholesky through PETSc: KSP PREONLY, PC CHOLESKY."""
    from petsc4py import PETSc

    i = PETSc.IntType
    A = PETSc.Mat().createAIJ(
        K.shape, csr=(K.indptr.astype(i), K.indices.astype(i), K.data), comm=PETSc.COMM_SELF
    )
    A.setOption(PETSc.Mat.Option.SPD, True)  # MUMPS's SYM = 1
    ksp = PETSc.KSP().create(PETSc.COMM_SELF)
    ksp.setOperators(A)
    ksp.setType("preonly")
    ksp.getPC().setType("cholesky")
    ksp.getPC().setFactorSolverType("mumps")
    ksp.setUp()
    x, y = A.createVecs()

    def solve(b):
        y.setArray(b)
        ksp.solve(y, x)
        return x.getArray().copy()

    fill = ksp.getPC().getFactorMatrix().getMumpsInfog(29)  # < 0: millions
    return solve, fill if fill >= 0 else -fill * 10**6


def factorise(method: str, K: sp.csr_matrix, dofs: np.ndarray):
    """(solve function, fill) of one method; fill is a count, None, or a function giving it."""
    kw = {"diag_pivot_thresh": 0.0, "options": {"SymmetricMode": True}}
    if method == "superlu-mmd":
        lu = spl.splu(K.tocsc(), permc_spec="MMD_AT_PLUS_A", **kw)
    elif method == "superlu-colamd":
        lu = spl.splu(K.tocsc(), permc_spec="COLAMD")
    elif method == "superlu-nd":
        order = nested_dissection(K, dofs)
        lu = spl.splu(K[order][:, order].tocsc(), permc_spec="NATURAL", **kw)

        def solve(b):
            x = np.empty_like(b)
            x[order] = lu.solve(b[order])
            return x

        return solve, lu.L.nnz + lu.U.nnz
    elif method == "cholmod":
        from sksparse.cholmod import cholesky

        f = cholesky(K.tocsc())
        return f.solve_A, lambda: f.L().nnz  # counted after the timing
    elif method == "mumps":
        return mumps(K)
    else:
        from staticdem.solve.direct import Pardiso

        f = Pardiso(K)
        return f.solve, None
    return lu.solve, lu.L.nnz + lu.U.nnz


def available(method: str) -> bool:
    need = NEEDS.get(method)
    if need is None or importlib.util.find_spec(need) is not None:
        return True
    print(f"skipping {method}: {need} is not installed", flush=True)
    return False


def measure(spacing: float, methods, repeats: int) -> list[dict]:
    rows = []
    for nu in NUS:
        K, dofs = bending_system(spacing, nu)
        b = np.random.default_rng(0).random(K.shape[0])
        times: dict[str, list[float]] = {m: [] for m in methods}
        out: dict[str, dict] = {}
        for _ in range(repeats):
            for m in methods:
                t0 = time.perf_counter()
                solve, fill = factorise(m, K, dofs)
                times[m].append(time.perf_counter() - t0)
                x = solve(b)
                out[m] = {
                    "fill": fill() if callable(fill) else fill,
                    "residual": float(np.linalg.norm(K @ x - b) / np.linalg.norm(b)),
                }
        for m in methods:
            rows.append(
                {"spacing": spacing, "nu": nu, "dofs": K.shape[0], "nnz": K.nnz, "method": m}
                | {"seconds": float(np.median(times[m])), "runs": times[m]}
                | out[m]
            )
            r = rows[-1]
            fill = f"{r['fill'] / 1e6:6.1f} M" if r["fill"] else "       "
            print(
                f"h-spacing {spacing:<7} nu {nu:<4} {r['dofs']:>7} DOFs {m:>15}: "
                f"{r['seconds']:7.2f} s  fill {fill}  residual {r['residual']:.1e}",
                flush=True,
            )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spacings", type=float, nargs="+", default=[0.125])
    parser.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args()
    methods = [m for m in METHODS if m in args.methods and available(m)]
    rows = [r for s in args.spacings for r in measure(s, methods, args.repeats)]
    from staticdem.post.io import write_json

    write_json(args.out, {"cpu_count": os.cpu_count(), "repeats": args.repeats, "rows": rows})
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
