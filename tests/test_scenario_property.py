"""Property test: malformed scenarios (random dicts, mutated valid ones, random text, random --set) give a
valid Scenario or a one-line ScenarioError, never another exception. 4 x 150 = 600 generated cases."""

from __future__ import annotations

import copy
import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from surena_sim.errors import ScenarioError
from surena_sim.scenario import (
    MIN_TIME_AFTER_PUSH_S,
    PLANTS,
    SUPPORTS,
    TERRAINS,
    Scenario,
    load_scenario,
    loads_scenario,
    scenario_from_dict,
    scenario_to_dict,
)

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

KEYS = [
    "name", "description", "duration", "seed", "terrain", "stance", "push", "controller", "sim", "video",
    "kind", "friction", "support", "start", "force", "params", "plant", "timestep", "control_rate",
    "sensor_noise", "allow_short", "width", "height", "fps", "slow_motion", "slow_window", "horizon", "x", "",
]  # fmt: skip

scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from([*TERRAINS, *SUPPORTS, *PLANTS, "cp_mpc", "ankle_cp", "nope"]),
)
values = st.recursive(
    scalars,
    lambda children: st.one_of(
        st.lists(children, max_size=5),
        st.dictionaries(st.sampled_from(KEYS) | st.text(max_size=6), children, max_size=5),
    ),
    max_leaves=20,
)
raw_dicts = st.dictionaries(st.sampled_from(KEYS), values, max_size=8)


def _check(outcome_fn):
    try:
        sc = outcome_fn()
    except ScenarioError as exc:
        message = str(exc)
        assert message and "\n" not in message, repr(message)
        return None
    assert isinstance(sc, Scenario)
    # what a valid scenario promises
    assert math.isfinite(sc.duration) and sc.duration > 0
    assert sc.terrain.kind in TERRAINS and sc.stance.support in SUPPORTS and sc.sim.plant in PLANTS
    assert sc.stance.support != "both" or sc.terrain.kind == "floor"
    assert sc.terrain.friction > 0
    for push in sc.pushes:
        assert len(push.force) == 3 and all(math.isfinite(f) for f in push.force)
        assert push.duration > 0 and push.start >= 0
        assert push.end <= sc.duration - (0 if sc.sim.allow_short else MIN_TIME_AFTER_PUSH_S) + 1e-9
    return sc


@SETTINGS
@given(raw_dicts)
def test_random_dicts(raw):
    _check(lambda: scenario_from_dict(raw, label="random"))


BASES = [
    scenario_to_dict(load_scenario(name)) for name in ("paper-rock", "quiet-stance", "paper-double-support")
]


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


@SETTINGS
@given(st.integers(0, len(BASES) - 1), st.data())
def test_mutated_valid_scenarios(base_index, data):
    raw = copy.deepcopy(BASES[base_index])
    for _ in range(data.draw(st.integers(1, 3))):
        paths = [p for p in _paths(raw) if p]
        path = data.draw(st.sampled_from(paths))
        parent = raw
        for part in path[:-1]:
            parent = parent[part]
        action = data.draw(st.sampled_from(["replace", "delete", "add"]))
        if action == "replace":
            parent[path[-1]] = data.draw(values)
        elif action == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[data.draw(st.sampled_from(KEYS))] = data.draw(values)
    _check(lambda: scenario_from_dict(raw, label="mutated"))


toml_fragments = st.lists(
    st.sampled_from(
        [
            "[terrain]\n",
            "[[push]]\n",
            "[sim]\n",
            "[controller.params]\n",
            "kind = 'rock'\n",
            "support = 'both'\n",
            "duration = 7.0\n",
            "duration = -1\n",
            "start = 1.0\n",
            "force = [1, 2, 3]\n",
            "force = [1, 2]\n",
            'name = "x"\n',
            "= 3\n",
            "[[[\n",
            "x = nan\n",
            "duration = inf\n",
            "plant = 'lipm'\n",
            "\x00",
            "seed = 99999999999999999999999\n",
            "a.b.c = 1\n",
            "[terrain]\nkind = 'floor'\n",
            "'''\n",
        ]
    )
    | st.text(max_size=20),
    max_size=12,
).map("".join)


@SETTINGS
@given(toml_fragments)
def test_random_text(text):
    _check(lambda: loads_scenario(text, label="text.toml"))


override_text = st.one_of(
    st.text(max_size=30),
    st.builds(
        lambda k, v: f"{k}={v}",
        st.sampled_from(
            [
                "push.0.force",
                "push.0",
                "push.1.start",
                "duration",
                "terrain.kind",
                "stance.support",
                "sim.plant",
                "controller.params.horizon",
                "controller.name",
                "push.0.force.0",
                "terrain",
                "video.fps",
                "a..b",
                "seed",
            ]
        ),
        st.sampled_from(
            [
                "[1, 2, 3]",
                "[1,2",
                "0.8",
                "-1",
                "nan",
                "inf",
                '"rock"',
                "rock",
                "both",
                "{}",
                "[]",
                "true",
                "1e999",
                "{start = 0.1, duration = 0.1, force = [1, 2, 3]}",
                "'''",
                "[[1]]",
                "",
            ]
        ),
    ),
)


@SETTINGS
@given(st.lists(override_text, max_size=3))
def test_random_overrides(overrides):
    _check(lambda: load_scenario("paper-rock", overrides))
