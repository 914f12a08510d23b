"""Simulate only what can contribute: effect selection, decoupled DOF groups, row dropping.

Three exact reductions, each decided from the assembled strain operators rather than
from a table of special cases:

- an effect whose weights are all zero (the volumetric terms at nu = 0) is not built;
- the six DOF types split into groups that no strain row couples. A flat plate gives
  bending (uz, rx, ry) and membrane (ux, uy, rz); a straight beam with a symmetric
  section gives axial, torsion and two bending planes; a block gives one group. Only
  the groups that carry a load or a prescribed value are solved, each on its own;
  the rest stay exactly zero;
- a strain row that touches only held DOFs adds nothing to the free system and is
  dropped, which is what clamped regions cost.

K restricted to one group's free DOFs is C_gf^T W C_gf; the held DOFs enter the right
side as -C_gf^T W C_gc u_c, with no matrix for them ever formed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .assembly import DOF_NAMES
from .effects import EFFECTS, Strain
from .errors import SingularSystemError
from .material import Material

GROUP_NAMES = {
    (2, 3, 4): "bending",
    (0, 1, 5): "membrane",
    (0,): "axial",
    (3,): "torsion",
    (0, 1, 2, 3, 4, 5): "all",
}
#: Effects whose every weight is proportional to Kv, which vanishes at nu = 0.
VOLUMETRIC = ("volumetric", "volumetric_bending")


def auto_effects(material: Material) -> tuple[tuple[str, ...], dict[str, str]]:
    """Every effect that can contribute, and the reason each dropped one cannot."""
    dropped = {}
    if material.Kv == 0.0:
        dropped = {name: "nu = 0 gives Kv = 0 (eq. 17)" for name in VOLUMETRIC}
    return tuple(e for e in EFFECTS if e not in dropped), dropped


def group_name(types: tuple[int, ...]) -> str:
    return GROUP_NAMES.get(types, "+".join(DOF_NAMES[t] for t in types))


def dof_groups(operators: list[sp.csr_matrix]) -> list[tuple[int, ...]]:
    """Partition the 6 DOF types into groups that no strain row couples.

    Two types are joined when some row has nonzeros on both; the groups are the
    connected components of that 6-node graph.
    """
    link = np.zeros((6, 6), bool)
    for c in operators:
        lengths = np.diff(c.indptr)
        rows = np.flatnonzero(lengths)
        types = c.indices % 6
        # every type in a row is linked to the type of the row's first entry
        lead = np.repeat(types[c.indptr[rows]], lengths[rows])
        link[lead, types] = True
    n, label = connected_components(sp.csr_matrix(link | link.T), directed=False)
    return sorted(tuple(int(t) for t in np.flatnonzero(label == g)) for g in range(n))


@dataclass(frozen=True)
class Subsystem:
    """One decoupled group's free system: K_ff x = rhs on the DOFs ``dofs``."""

    name: str
    types: tuple[int, ...]
    dofs: np.ndarray  # global free DOF indices of the group
    K: sp.csr_matrix | StrainOperator
    rhs: np.ndarray
    rows_kept: int
    rows_total: int


def clean(strain: Strain) -> Strain:
    """Drop stored zeros, so that a row's sparsity says which DOFs it really touches."""
    c = strain.operator
    c.eliminate_zeros()  # in place: the operator is this effect's own, freshly built
    return Strain(strain.name, c, strain.weights)


def restrict_columns(c: sp.csr_matrix, local: np.ndarray) -> sp.csr_matrix:
    """C with only the columns where ``local >= 0``, renumbered to ``local``, by rows."""
    new = local.astype(c.indices.dtype)[c.indices]
    kept = np.flatnonzero(new >= 0)
    # the kept entries before each row start; np.cumsum of a boolean mask is slow
    indptr = np.searchsorted(kept, c.indptr).astype(c.indptr.dtype)
    return sp.csr_matrix(
        (c.data[kept], new[kept], indptr), shape=(c.shape[0], int(local.max()) + 1)
    )


def check_stiffness(strains: list[Strain], held_mask: np.ndarray) -> None:
    """Refuse a free DOF that no strain row reaches: it is a mechanism, loaded or not."""
    reached = np.zeros(held_mask.size, bool)
    for s in strains:
        reached[s.operator.indices] = True
    loose = np.flatnonzero(~reached & ~held_mask)
    if loose.size:
        dof = int(loose[0])
        raise SingularSystemError(
            f"effects: {loose.size} free DOF(s) have no stiffness, first DOF {DOF_NAMES[dof % 6]} of "
            f"particle {dof // 6}; the effects ({', '.join(s.name for s in strains)}) leave them free"
        )


def build_subsystems(
    strains: list[Strain],
    f: np.ndarray,
    held_mask: np.ndarray,
    held_values: np.ndarray,
    groups: list[tuple[int, ...]],
    matrix_free: bool = False,
) -> tuple[list[Subsystem], list[str]]:
    """The loaded groups' free systems, and the names of the groups left at zero.

    With ``matrix_free`` each system's K is a :class:`StrainOperator` instead of a matrix.
    """
    n_dofs = f.size
    dof_type = np.arange(n_dofs) % 6
    check_stiffness(strains, held_mask)
    loaded = (f != 0) | (held_mask & (held_values != 0))
    # all effects' rows in one operator: one product per group instead of one per effect
    c_all = sp.vstack([s.operator for s in strains], format="csr")
    w_all = np.concatenate([s.weights for s in strains])
    systems, idle = [], []
    for types in groups:
        in_group = np.isin(dof_type, types)
        if not np.any(loaded & in_group):
            idle.append(group_name(types))
            continue
        free = np.flatnonzero(in_group & ~held_mask)
        local = np.full(n_dofs, -1)
        local[free] = np.arange(free.size)
        cf = restrict_columns(c_all, local)
        rows = np.flatnonzero(np.diff(cf.indptr))  # rows that reach a free DOF
        cf, w = cf[rows], w_all[rows]
        weighted = sp.csr_matrix(
            (cf.data * np.repeat(w, np.diff(cf.indptr)), cf.indices, cf.indptr), shape=cf.shape
        )
        K = StrainOperator(cf, w) if matrix_free else (cf.T.tocsr() @ weighted).tocsr()
        rhs = f[free].astype(float)
        held = np.flatnonzero(in_group & held_mask)
        if held.size and np.any(held_values[held]):
            rhs -= weighted.T @ (c_all[rows][:, held] @ held_values[held])
        systems.append(
            Subsystem(group_name(types), types, free, K, rhs, int(rows.size), int(c_all.shape[0]))
        )
    return systems, idle


class StrainOperator:
    """K_ff = C_f^T diag(w) C_f applied as products, never formed (``solver.method =
    "matrix_free"``).

    It stores the strain rows, which on a plate's bending subsystem need less memory
    than K itself, because the volumetric terms couple two rings of neighbours in K
    but only one in each row of C.
    """

    def __init__(self, cf: sp.csr_matrix, w: np.ndarray) -> None:
        self.cf, self.cft, self.w = cf, cf.T.tocsr(), w
        self.shape = (cf.shape[1], cf.shape[1])
        self.nnz = cf.nnz

    def __matmul__(self, x: np.ndarray) -> np.ndarray:
        return self.cft @ (self.w * (self.cf @ x))

    def diagonal(self) -> np.ndarray:
        return np.asarray(self.cf.multiply(self.cf).T @ self.w).ravel()

    def abs_matvec(self, x: np.ndarray) -> np.ndarray:
        """|C|^T w |C| x, an upper bound of |K| x (for the rounding floor)."""
        a = abs(self.cf)
        return a.T @ (self.w * (a @ x))

    def tocsr(self) -> StrainOperator:
        return self


def describe(
    effects: tuple[str, ...], dropped: dict[str, str], systems: list[Subsystem], idle: list[str]
) -> list[str]:
    """Lines for the run report: what was simulated, and why the rest was not."""
    lines = [f"effects simulated: {', '.join(effects)}"]
    lines += [f"effect dropped: {name} ({why})" for name, why in dropped.items()]
    for s in systems:
        lines.append(
            f"subsystem {s.name} ({'+'.join(DOF_NAMES[t] for t in s.types)}): {s.dofs.size} free DOFs, "
            f"{s.rows_kept} of {s.rows_total} strain rows reach them"
        )
    lines += [
        f"subsystem {name}: not solved (no load or prescribed value acts on it; it stays 0)"
        for name in idle
    ]
    return lines
