"""Mesh type and solver axes: four mesh recipes x direct and AMG at three tolerances.

Run:  python benchmarks/converge_axes.py [--out DIR] [--figures docs/figures] [extra converge args]

The same as

    staticdem converge --table1 --cases 0.25:0.1 0.49:0.025 \\
        --mesh jittered cvt jittered-rings cvt-rings \\
        --solver direct amg:1e-4 amg:1e-6 amg:1e-8 \\
        --coarsest 1.0 --levels 4 --budget 60 \\
        --fem morley rm --fem-solver spsolve splu-sym --out DIR

on two Table 1 cases: the default scene's (nu = 0.25, h = 0.1 m) and the thin,
nearly incompressible one (nu = 0.49, h = 0.025 m). Runs that the budget predicts to
take over 60 s are skipped and listed. Rerunning resumes; with --figures the PNGs
are copied there with the prefix ``axes_``.
"""

from __future__ import annotations

import sys

from converge_table1 import run

ARGS = [
    "--table1",
    "--cases", "0.25:0.1", "0.49:0.025",
    "--mesh", "jittered", "cvt", "jittered-rings", "cvt-rings",
    "--solver", "direct", "amg:1e-4", "amg:1e-6", "amg:1e-8",
    "--coarsest", "1.0",
    "--levels", "4",
    "--budget", "60",
]  # fmt: skip

if __name__ == "__main__":
    sys.exit(run("axes", ARGS))
