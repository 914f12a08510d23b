"""Thin plates down to h/D_eq = 1e-3: eq. 49 keeps them from locking."""

from __future__ import annotations

import numpy as np
import pytest

from ._common import energy_balance, table1_case


@pytest.mark.parametrize("h", [0.025, 0.005, 0.0005])
def test_thin_plate_with_the_locking_reduction_is_within_one_percent(h):
    r = table1_case(0.25, h)
    ratio = float(np.mean(r.assembly.distances)) / h
    assert ratio >= 20
    assert np.all(np.isfinite(r.displacement))
    assert r.solution.residual <= max(r.scene.solver.tol, r.solution.residual_floor)
    # measured: -0.002 %, -0.075 %, -0.26 % at D/h = 22, 111, 1113
    assert abs(r.reference["rel_error_center"]) <= 0.01
    internal, external = energy_balance(r)
    assert internal == pytest.approx(external, rel=1e-9)


def test_without_the_reduction_thin_plates_lock():
    # measured: -1.0 % at D/h = 22, -10.6 % at 111, -90 % at 1113
    errors = [
        table1_case(0.25, h, locking_reduction=False).reference["rel_error_center"]
        for h in (0.025, 0.005, 0.0005)
    ]
    assert errors[0] < -0.005 and errors[1] < -0.08 and errors[2] < -0.8
    assert errors[0] > errors[1] > errors[2]  # locking grows with D/h
