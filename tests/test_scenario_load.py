"""Scenario loading: the bundled files, overrides, and one-line errors naming the file and the key."""

from __future__ import annotations

from pathlib import Path

import pytest

from surena_sim.errors import ScenarioError
from surena_sim.scenario import (
    Scenario,
    apply_override,
    list_bundled,
    load_scenario,
    loads_scenario,
    scenario_from_dict,
    scenario_to_dict,
    with_overrides,
)

CONTRACT_PUSHES = {
    "paper-double-support": ("floor", "both", (360.0, 140.0, 0.0)),
    "paper-lumber": ("lumber", "right", (350.0, 100.0, 0.0)),
    "paper-rock": ("rock", "right", (140.0, 100.0, 0.0)),
}

VALID = """
name = "t"
duration = 7.0
[terrain]
kind = "rock"
[stance]
support = "right"
[[push]]
start = 1.0
duration = 0.05
force = [140.0, 100.0, 0.0]
[controller]
name = "cp_mpc"
[sim]
plant = "lipm"
"""


def test_bundled_scenarios_are_the_contract_ones():
    names = [name for name, _ in list_bundled()]
    assert names == sorted(["quiet-stance", "paper-double-support", "paper-lumber", "paper-rock"])
    for name, description in list_bundled():
        assert description and not description.startswith("INVALID"), (name, description)


@pytest.mark.parametrize("name", sorted(CONTRACT_PUSHES))
def test_paper_scenarios_match_the_contract(name):
    sc = load_scenario(name)
    terrain, support, force = CONTRACT_PUSHES[name]
    assert sc.name == name
    assert (sc.terrain.kind, sc.stance.support) == (terrain, support)
    assert len(sc.pushes) == 1
    assert sc.pushes[0].force == force
    assert sc.pushes[0].duration == pytest.approx(0.05)
    assert sc.pushes[0].start == pytest.approx(1.0)
    assert sc.duration == pytest.approx(7.0)
    assert sc.source is not None and sc.source.name == f"{name}.toml"


def test_quiet_stance_has_no_push():
    sc = load_scenario("quiet-stance")
    assert sc.pushes == () and sc.stance.support == "both" and sc.terrain.kind == "floor"
    assert sc.duration >= 5.0


def test_a_path_loads_like_a_name(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(VALID.replace('name = "t"\n', ""))
    sc = load_scenario(path)
    assert sc.name == "mine"  # no name: the file's stem
    assert sc.source == path
    assert load_scenario(str(path)) == sc


def test_overrides_change_the_values():
    sc = load_scenario(
        "paper-rock",
        [
            "push.0.force=[200.0, 0, 0]",
            "terrain.friction=0.8",
            "controller.params.horizon=1.2",
            "sim.plant=lipm",  # a bare word is a string
            'terrain.kind="lumber"',
            "duration=8",
            "seed=7",
        ],
    )
    assert sc.pushes[0].force == (200.0, 0.0, 0.0)
    assert sc.terrain.friction == 0.8 and sc.terrain.kind == "lumber"
    assert sc.controller.params["horizon"] == 1.2
    assert sc.controller.params["torque_limit"] == 190.0  # the file's param is kept
    assert sc.sim.plant == "lipm" and sc.duration == 8.0 and sc.seed == 7


def test_an_override_can_add_a_push_and_a_table():
    sc = load_scenario("quiet-stance", ["push.0={start = 0.5, duration = 0.1, force = [10, 0, 0]}"])
    assert sc.pushes[0].force == (10.0, 0.0, 0.0) and sc.pushes[0].duration == pytest.approx(0.1)
    sc = load_scenario("paper-rock", ["push.1.start=1.5", "push.1.duration=0.1", "push.1.force=[0, 50, 0]"])
    assert len(sc.pushes) == 2 and sc.pushes[1].force == (0.0, 50.0, 0.0)


def test_to_dict_round_trips():
    for name, _ in list_bundled():
        sc = load_scenario(name)
        again = scenario_from_dict(scenario_to_dict(sc), source=sc.source)
        assert again == sc


def test_with_overrides_on_a_scenario_object():
    sc = with_overrides(load_scenario("paper-rock"), ["push.0.force=[1, 2, 3]"])
    assert sc.pushes[0].force == (1.0, 2.0, 3.0)
    with pytest.raises(ScenarioError, match=r"paper-rock.toml: push\[0\].duration: must be > 0"):
        with_overrides(sc, ["push.0.duration=0"])


def test_apply_override_reports_the_key_in_error_form():
    raw = {"push": [{"start": 1.0}]}
    assert apply_override(raw, "push.0.force=[1,2,3]") == "push[0].force"
    assert raw["push"][0]["force"] == [1, 2, 3]


# (overrides, regex the message must match); every message is one line naming file and key
BAD_OVERRIDES = [
    (["push.0.duration=-0.1"], r"paper-rock\.toml: push\[0\]\.duration: must be > 0, got -0\.1 \(from --set"),
    (["push.0.duration=0"], r"push\[0\]\.duration: must be > 0"),
    (["push.0.start=-1"], r"push\[0\]\.start: must be >= 0"),
    (["push.0.force=[1, 2]"], r"push\[0\]\.force: must have 3 elements, got 2"),
    (["push.0.force=[1, 2, 3, 4]"], r"push\[0\]\.force: must have 3 elements, got 4"),
    (["push.0.force=[nan, 0, 0]"], r"push\[0\]\.force\[0\]: must be finite, got nan"),
    (["push.0.force=[inf, 0, 0]"], r"push\[0\]\.force\[0\]: must be finite, got inf"),
    (["push.0.force=12"], r"push\[0\]\.force: must be an array of 3 numbers"),
    (['push.0.force=["a", 0, 0]'], r"push\[0\]\.force\[0\]: must be a number, got 'a'"),
    (["duration=nan"], r"duration: must be finite"),
    (["duration=-1"], r"duration: must be > 0"),
    (["duration=0"], r"duration: must be > 0"),
    (["duration=true"], r"duration: must be a number, got True"),
    (
        ["duration=5"],
        r"push\[0\]: must end by duration - 5 s = 0 s .*ends at 1\.05 s \(from --set duration=5\)",
    ),
    (["push.0.start=2.5"], r"push\[0\]: must end by duration - 5 s = 2 s"),
    (["terrain.kind=sand"], r"terrain\.kind: unknown terrain 'sand' \(valid: floor, lumber, rock, mat\)"),
    (["stance.support=three"], r"stance\.support: unknown support 'three' \(valid: both, left, right\)"),
    (["stance.support=both"], r"stance\.support: terrain 'rock' cannot host support 'both'"),
    (["terrain.kind=lumber", "stance.support=both"], r"stance\.support: terrain 'lumber' cannot host"),
    (["sim.plant=gazebo"], r"sim\.plant: unknown plant 'gazebo' \(valid: mujoco, lipm\)"),
    (["controller.name=nope"], r"controller\.name: unknown controller 'nope' \(available: .*cp_mpc"),
    (["terrain.friction=0"], r"terrain\.friction: must be > 0"),
    (["terrain.frction=1"], r"terrain\.frction: unknown key \(valid: kind, friction\)"),
    (["colour=1"], r"colour: unknown key \(valid: name, description, duration"),
    (["push.0.strength=1"], r"push\[0\]\.strength: unknown key \(valid: start, duration, force, body"),
    (["push.1.start=2"], r"push\[1\]\.duration: required key is missing"),
    (["sim.timestep=0.0003"], r"sim\.control_rate: the control period .* whole number of timesteps .*--set"),
    (["sim.control_rate=2000"], r"sim\.control_rate: must not exceed the physics rate 1/timestep = 1000 Hz"),
    (["video.width=10"], r"video\.width: must be in \[16, 4096\]"),
    (["video.fps=2.5"], r"video\.fps: must be an integer"),
    (["seed=-1"], r"seed: must be in"),
    (["controller.params=3"], r"controller\.params: must be a table"),
    (["terrain=3"], r"terrain: must be a table"),
    (["sim.allow_short=1"], r"sim\.allow_short: must be true or false"),
    (['robot.flywheel="rigid"'], r"robot\.flywheel: .*rigid.*joints, composite"),
    # malformed --set
    (["duration"], r"--set duration: expected KEY=VALUE"),
    (["=3"], r"--set =3: KEY must be a dotted path"),
    (["push..force=1"], r"KEY must be a dotted path"),
    (["push.0.force=[1, 2"], r"--set push\.0\.force=\[1, 2: VALUE is not a TOML value"),
    (["push.7.start=1"], r"push has 1 entries, index 7 is out of range"),
    (["name.x=1"], r"name is a value, not a table or array"),
    (["push.x=1"], r"push is an array, index it with a number"),
]


@pytest.mark.parametrize(("overrides", "pattern"), BAD_OVERRIDES)
def test_bad_values_give_one_line_naming_file_and_key(overrides, pattern):
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper-rock", overrides)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("scenarios/paper-rock.toml: ") or "paper-rock.toml: " in message
    assert __import__("re").search(pattern, message), message


def test_allow_short_permits_a_short_run_but_not_a_push_past_the_end():
    sc = load_scenario("paper-rock", ["sim.allow_short=true", "duration=1.5"])
    assert sc.duration == 1.5 and sc.sim.allow_short
    with pytest.raises(ScenarioError, match=r"push\[0\]: must end within the run"):
        load_scenario("paper-rock", ["sim.allow_short=true", "duration=1.02"])


def test_missing_file_and_unknown_name(tmp_path):
    with pytest.raises(
        ScenarioError, match=r"no_such\.toml: no such scenario file \(bundled scenarios: paper"
    ):
        load_scenario(tmp_path / "no_such.toml")
    with pytest.raises(
        ScenarioError, match=r"paper-moon: not a file nor a bundled scenario \(bundled: paper"
    ):
        load_scenario("paper-moon")


def test_toml_syntax_error_names_the_line(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text('name = "x"\nduration = 7.0\n[terrain\nkind = "floor"\n')
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert "broken.toml: TOML syntax error" in message and "line 3" in message and "\n" not in message


def test_not_utf8_and_a_folder(tmp_path):
    path = tmp_path / "bin.toml"
    path.write_bytes(b"name = \xff\xfe\n")
    with pytest.raises(ScenarioError, match=r"bin\.toml: "):
        load_scenario(path)
    folder = tmp_path / "dir.toml"
    folder.mkdir()
    with pytest.raises(ScenarioError, match=r"dir\.toml: "):
        load_scenario(folder)


def test_loads_scenario_uses_the_label():
    with pytest.raises(ScenarioError, match=r"^mine: push\[0\]\.force: must have 3 elements"):
        loads_scenario(VALID.replace("[140.0, 100.0, 0.0]", "[1.0]"), label="mine")
    sc = loads_scenario(VALID)
    assert isinstance(sc, Scenario) and sc.sim.plant == "lipm"


def test_a_single_push_table_is_accepted():
    sc = loads_scenario(VALID.replace("[[push]]", "[push]"))
    assert len(sc.pushes) == 1


def test_errors_quote_long_values_briefly():
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper-rock", ['description=["' + "x" * 500 + '"]'])
    assert len(str(info.value)) < 300


def test_scenario_files_are_where_paths_says():
    from surena_sim.paths import scenarios_dir

    assert {p.stem for p in Path(scenarios_dir()).glob("*.toml")} == {n for n, _ in list_bundled()}
