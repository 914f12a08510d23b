"""Issue 18's acceptance study: the DEM against the Reissner-Mindlin peer on one factorisation.

Run:  python benchmarks/converge_fem_peer.py [--out DIR] [--figures docs/figures] [extra converge args]

The same as

    staticdem converge --table1 --model consistent --mesh jittered-rings --solver direct \\
        --coarsest 1.0 --ratio 1.41421356 --levels 9 \\
        --fem rm --fem-nrefs 2 3 4 5 6 7 8 --fem-solver direct --repeats 3 --out DIR

(the nine Table 1 cases under the consistent model with eq. 44's shear factor 2/3,
unrelaxed jittered seeds with conforming rings, 469 to 123 486 particles; the peer's
kappa is 2/3 too, on 314 to 1 181 186 DOFs; both factorise with staticdem's direct
solver, PARDISO where pypardiso is installed; every run's time is the fastest of
three, whole run including the mesh). About 6 minutes on 2 cores. Then, per case and
target (1 %, 0.1 %, 0.01 % of eq. 44), the time of the cheapest DEM run that holds it
from its level on, the peer's, and their ratio, printed and written to
DIR/acceptance.json.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from converge_table1 import run

from staticdem.studies.converge.analysis import TARGETS

ARGS = [
    "--table1",
    "--model", "consistent",
    "--mesh", "jittered-rings",
    "--solver", "direct",
    "--coarsest", "1.0",
    "--ratio", "1.41421356",
    "--levels", "9",
    "--fem", "rm",
    "--fem-nrefs", "2", "3", "4", "5", "6", "7", "8",
    "--fem-solver", "direct",
    "--repeats", "3",
]  # fmt: skip


def acceptance(study: str) -> list[dict]:
    """Per case and target: the cheapest DEM and FEM runs that hold it, and DEM / FEM."""
    report = json.loads(Path(study, "converge.json").read_text())
    rows = []
    for case, info in report["cases"].items():
        cheapest = info["cheapest"]["eq44"]
        for target in TARGETS:
            dem, fem = cheapest[f"dem {target:g}"], cheapest[f"fem {target:g}"]
            ratio = (
                dem["wall_seconds"] / fem["wall_seconds"]
                if dem and fem
                else (0.0 if dem else None)  # 0: only the DEM holds it
            )
            rows.append({"case": case, "target": target, "dem": dem, "fem": fem, "ratio": ratio})
    return rows


def show(rows: list[dict]) -> str:
    """The acceptance table as Markdown."""

    def cell(best: dict | None) -> str:
        return "not reached" if best is None else f"{best['n']}, {best['wall_seconds']:.3f} s"

    lines = [
        "| case | target | DEM: particles, s | FEM: DOFs, s | DEM / FEM |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        ratio = "-" if r["ratio"] is None else f"{r['ratio']:.2f}"
        lines.append(
            f"| {r['case']} | {100 * r['target']:g} % | {cell(r['dem'])} | {cell(r['fem'])} "
            f"| {ratio} |"
        )
    held = [r["ratio"] for r in rows if r["ratio"] is not None]
    lines.append(
        f"\n{sum(x <= 1.0 for x in held)} of {len(rows)} (case, target) pairs have "
        f"DEM / FEM <= 1; worst {max(held):.2f}"
    )
    return "\n".join(lines)


if __name__ == "__main__":
    where = argparse.ArgumentParser(add_help=False)
    where.add_argument("--out", default="benchmarks/results/converge_fem_peer")
    out = where.parse_known_args()[0].out
    code = run("fem_peer", ARGS, fem=False)
    if code == 0:
        rows = acceptance(out)
        print(show(rows))
        Path(out, "acceptance.json").write_text(json.dumps(rows, indent=1) + "\n")
        print(f"wrote {Path(out, 'acceptance.json')}")
    sys.exit(code)
