"""What each effect costs: strain-operator build time, rows and nonzeros, on one plate.

Run:  python benchmarks/bench_effects.py [--n 100000] [--out FILE]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from staticdem import seeds
from staticdem.effects import EFFECTS, Options
from staticdem.geometry import plate
from staticdem.io import write_json
from staticdem.material import Material


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--out", default="benchmarks/results/effects.json")
    args = parser.parse_args()
    spacing = 22.0 / np.sqrt(args.n)
    points = seeds.jitter(seeds.lattice([-11, -11], [11, 11], spacing), spacing, 0.25, seed=0)
    asm = plate(points, [[-11, -11], [11, -11], [11, 11], [-11, 11]], 0.1)
    material, options = Material(1.0e7, 0.25), Options()
    rows, total = [], 0.0
    for name, module in EFFECTS.items():
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            strain = module.strain(asm, material, options)
            k = strain.stiffness()
            best = min(best, time.perf_counter() - t0)
        total += best
        rows.append(
            {
                "effect": name,
                "seconds": best,
                "rows": strain.operator.shape[0],
                "nnz_C": int(strain.operator.nnz),
                "nnz_K": int(k.nnz),
            }
        )
        print(
            f"{name:>20}: {best:6.3f} s  ({strain.operator.shape[0]:>8} rows, "
            f"{strain.operator.nnz:>9} nnz in C, {k.nnz:>9} in K)"
        )
    rate = asm.n_links / total
    print(
        f"{asm.n_particles} particles, {asm.n_links} links: all effects {total:.2f} s, "
        f"{rate / 1e6:.2f} M links/s (target 1 M links/s)"
    )
    write_json(
        args.out,
        {
            "n_particles": asm.n_particles,
            "n_links": asm.n_links,
            "effects": rows,
            "total_seconds": total,
            "links_per_second": rate,
        },
    )


if __name__ == "__main__":
    main()
