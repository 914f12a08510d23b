"""Mesh type and solver axes: four mesh recipes x direct and AMG at three tolerances.

Run:  python benchmarks/converge_axes.py [--out DIR] [--figures docs/figures] [extra converge args]

The same as two sweeps into one study folder,

    staticdem converge --table1 --cases 0.25:0.1 0.49:0.025 \\
        --mesh jittered cvt jittered-rings cvt-rings \\
        --solver direct amg:1e-4 amg:1e-6 \\
        --coarsest 1.0 --levels 4 --budget 120 \\
        --fem morley rm --fem-solver spsolve splu-sym --out DIR
    staticdem converge --table1 --cases 0.25:0.1 0.49:0.025 \\
        --mesh jittered cvt jittered-rings cvt-rings \\
        --solver amg:1e-8 --coarsest 1.0 --levels 3 --out DIR

on two Table 1 cases: the default scene's (nu = 0.25, h = 0.1 m) and the thin,
nearly incompressible one (nu = 0.49, h = 0.025 m), from spacing 1.0 m to 0.125 m
(about 470 to 31 000 particles). AMG at tol 1e-8 stops one level short: at 31 000
particles its CG stagnates for 2000 iterations and falls back to the direct solver
(about 300 s a run). Runs that the budget predicts to take over 120 s are skipped and
listed. Rerunning resumes; with --figures the PNGs are copied there with the prefix
``axes_``.
"""

from __future__ import annotations

import sys

from converge_table1 import run

COMMON = [
    "--table1",
    "--cases", "0.25:0.1", "0.49:0.025",
    "--mesh", "jittered", "cvt", "jittered-rings", "cvt-rings",
    "--coarsest", "1.0",
]  # fmt: skip
TIGHT = [*COMMON, "--solver", "amg:1e-8", "--levels", "3", "--no-plot"]
ARGS = [*COMMON, "--solver", "direct", "amg:1e-4", "amg:1e-6", "--levels", "4", "--budget", "120"]

if __name__ == "__main__":
    code = run("axes", [*TIGHT, "--quiet"], fem=False, figures=False)
    sys.exit(code or run("axes", ARGS))
