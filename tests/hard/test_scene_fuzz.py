"""Random and mutated scenes: every outcome is a result or one of the project's errors."""

from __future__ import annotations

import copy
import warnings

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from staticdem.errors import StaticDemError
from staticdem.scene import SCHEMA, load_scene, run

BASE = {
    "geometry": {
        "kind": "plate",
        "size": [3.0, 3.0],
        "thickness": 0.1,
        "seeds": {"method": "jittered", "spacing": 0.5, "seed": 0},
    },
    "material": {"E": 1.0e6, "nu": 0.3},
    "supports": [{"kind": "clamped", "outside_circle": {"center": [0.0, 0.0], "radius": 1.2}}],
    "loads": [{"type": "pressure", "value": 1.0}],
    "solver": {"method": "direct"},
    "probes": [{"name": "c", "point": [0.0, 0.0, 0.0]}],
}

ATOMS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-5, 5),
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.text(max_size=6),
    st.lists(st.floats(-3, 3), max_size=4),
)


def paths(d, prefix=()):
    for k, v in d.items():
        yield (*prefix, k)
        if isinstance(v, dict):
            yield from paths(v, (*prefix, k))
        elif isinstance(v, list):
            for i, item in enumerate(v):
                if isinstance(item, dict):
                    yield from paths(item, (*prefix, k, i))


ALL_PATHS = list(paths(BASE))
KNOWN_KEYS = sorted({k for k in SCHEMA} | {"kind", "radius", "spacing", "method", "value", "nu"})


def outcome(scene: dict) -> None:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = run(load_scene(scene))
    except StaticDemError as exc:
        assert "\n" not in str(exc)
        return
    assert np.all(np.isfinite(result.displacement))
    assert result.solution.residual <= max(result.scene.solver.tol, result.solution.residual_floor)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(ALL_PATHS), ATOMS), min_size=1, max_size=3))
def test_mutated_scenes_give_a_result_or_a_project_error(mutations):
    scene = copy.deepcopy(BASE)
    for path, value in mutations:
        node = scene
        for key in path[:-1]:
            # an earlier mutation may have emptied or replaced a table on this path
            if isinstance(node, list) and not (isinstance(key, int) and key < len(node)):
                break
            node = node[key]
            if not isinstance(node, dict | list):
                break
        else:
            if isinstance(node, dict):
                node[path[-1]] = value
            elif isinstance(node, list) and isinstance(path[-1], int) and path[-1] < len(node):
                node[path[-1]] = value
    outcome(scene)


@settings(max_examples=40, deadline=None)
@given(
    st.dictionaries(
        st.sampled_from([*KNOWN_KEYS, "junk"]),
        st.one_of(ATOMS, st.dictionaries(st.text(max_size=4), ATOMS, max_size=3)),
        max_size=5,
    )
)
def test_random_scene_dicts_give_a_result_or_a_project_error(scene):
    outcome(scene)


@settings(max_examples=30, deadline=None)
@given(st.sampled_from(ALL_PATHS))
def test_deleting_any_key_gives_a_result_or_a_project_error(path):
    scene = copy.deepcopy(BASE)
    node = scene
    for key in path[:-1]:
        node = node[key]
    del node[path[-1]]
    outcome(scene)
