"""The terrain registry: one module per kind, no branches on a kind's name elsewhere, the soft mat."""

from __future__ import annotations

import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

from surena_sim.cli import main
from surena_sim.errors import ModelError, ScenarioError
from surena_sim.scenario import loads_scenario
from surena_sim.scene import build_scene
from surena_sim.terrains import TERRAINS, get_terrain

PACKAGE = Path(__file__).resolve().parents[1] / "surena_sim"


def test_registry_lists_every_kind_with_its_model():
    assert set(TERRAINS) == {"floor", "lumber", "rock", "mat"}
    for name, terrain in TERRAINS.items():
        assert terrain.name == name and terrain.model_path().is_file() and terrain.supports


def test_unknown_kind_is_a_one_line_error(capsys, tmp_path):
    with pytest.raises(ModelError, match="unknown terrain 'ice'; valid: floor, lumber, rock, mat"):
        get_terrain("ice")
    with pytest.raises(ScenarioError, match=r"terrain\.kind: unknown terrain 'ice'"):
        loads_scenario('[terrain]\nkind = "ice"\n')
    out = tmp_path / "out"
    assert main(["run", "quiet-stance", "--set", "terrain.kind=ice", "--out", str(out)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1 and not out.exists()


def test_no_module_outside_the_terrains_branches_on_a_kind_name():
    pattern = re.compile(r"""(kind|terrain)\s*==\s*["'](floor|lumber|rock|mat)["']""")
    offenders = [
        str(p.relative_to(PACKAGE))
        for p in PACKAGE.rglob("*.py")
        if "terrains" not in p.parts and pattern.search(p.read_text())
    ]
    assert offenders == []


def test_mat_hosts_every_stance_and_sinks_more_than_the_floor():
    floor = build_scene("floor", "both")
    mat = build_scene("mat", "both")
    assert mat.support_height_m == pytest.approx(0.04)
    # the soft mat (solref 0.05 s) lets the soles sink deeper than the floor (0.01 s) under the same weight
    sink = {}
    for name, scene in (("floor", floor), ("mat", mat)):
        data = scene.make_data()
        sole = scene.sole_site_ids["left"]
        sink[name] = scene.support_height_m - data.site_xpos[sole][2]
    assert sink["mat"] > 5 * sink["floor"] > 0.0
    one = build_scene("mat", "right")
    assert one.stance_sides == ("right",)
    with pytest.raises(ScenarioError, match="cannot host support 'both'"):
        loads_scenario('[terrain]\nkind = "lumber"\n[stance]\nsupport = "both"\n')


def test_mat_footprint_is_the_sole_rectangle():
    from surena_sim.plants.mujoco import MujocoPlant

    plant = MujocoPlant(loads_scenario('[terrain]\nkind = "mat"\n'), mode="posture")
    plant.reset()
    pts = plant.footprint_points_in_world()
    assert pts.shape == (8, 2)
    xs = np.sort(np.unique(np.round(pts[:, 0], 6)))
    assert xs[-1] - xs[0] == pytest.approx(0.25, abs=1e-4)  # the 25 cm sole


@pytest.mark.slow
def test_quiet_stance_on_the_mat(tmp_path):
    from surena_sim.runner import run

    result = run("quiet-stance", overrides=["terrain.kind=mat", "duration=2"], out_dir=tmp_path)
    assert result.recovered, result.summary["failure"]
    assert result.summary["final_cp_error_m"] < 0.005


def test_a_sole_across_the_beam_keeps_its_four_contacts_while_it_rocks():
    """A 33 kg sole box resting across the lumber beam, rocked by small roll / pitch / yaw moments.

    MuJoCo's box-box collider drops such a sole from four contact points to one between two steps (the load
    then jumps between 60 and 930 N); the beam's collision mesh keeps all four and the load steady.
    """
    spec = mujoco.MjSpec.from_file(str(get_terrain("lumber").model_path()))
    foot = spec.worldbody.add_body(name="foot", pos=[0.0, 0.0, 0.1 + 0.015 - 1e-4])
    foot.add_freejoint()
    foot.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.085, 0.03, 0.015], mass=33.0, contype=2, conaffinity=1
    )
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    model = spec.compile()
    data = mujoco.MjData(model)
    body = model.body("foot").id
    counts, loads = [], []
    for k in range(3000):
        t = k * model.opt.timestep
        data.xfrc_applied[body, 3:] = [2.0 * np.sin(8.2 * t), 3.0 * np.sin(4.4 * t), 0.5 * np.sin(1.9 * t)]
        mujoco.mj_step(model, data)
        if t > 0.5:
            counts.append(data.ncon)
            loads.append(sum(_normal_force(model, data, i) for i in range(data.ncon)))
    weight = 33.0 * 9.81
    assert min(counts) >= 3
    assert max(abs(f - weight) for f in loads) < 0.05 * weight


def _normal_force(model: mujoco.MjModel, data: mujoco.MjData, i: int) -> float:
    force = np.zeros(6)
    mujoco.mj_contactForce(model, data, i, force)
    return float(force[0])
