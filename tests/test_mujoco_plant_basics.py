"""The MuJoCo plant: rates, the push window, oracle labelling, posture placeholder, illegal contacts."""

from __future__ import annotations

import numpy as np
import pytest

from surena_sim.controller import BalanceCommand
from surena_sim.errors import ModelError
from surena_sim.plants.mujoco import MujocoPlant
from surena_sim.scenario import Push, Scenario, SimSpec, StanceSpec, TerrainSpec


def _scenario(terrain: str = "floor", support: str = "both", **sim) -> Scenario:
    return Scenario(
        name="t",
        duration=1.0,
        terrain=TerrainSpec(kind=terrain),
        stance=StanceSpec(support=support),
        sim=SimSpec(**sim),
    )


def _hold(est) -> BalanceCommand:
    c = np.asarray(est.com_in_world[:2], dtype=float)
    return BalanceCommand(c.copy(), np.zeros(2), c.copy())


def test_rates_and_substeps() -> None:
    """A 500 Hz control loop on a 1 ms timestep takes two physics steps per control period."""
    plant = MujocoPlant(_scenario(control_rate=500.0))
    assert plant.name == "mujoco" and plant.substeps == 2
    assert plant.control_period_s == pytest.approx(0.002)
    est = plant.reset()
    sample = plant.step(_hold(est), ())
    assert sample.estimate.time_s == pytest.approx(0.002)
    assert plant.robot.mass_kg == pytest.approx(98.0, rel=0.05)
    with pytest.raises(ModelError, match="control_rate"):
        MujocoPlant(_scenario(control_rate=300.0))


def test_push_only_inside_its_window_and_oracle_label() -> None:
    """The applied push is the scenario's inside [start, end) and zero outside; xfrc is cleared afterwards;
    the true push reaches the estimate only in oracle mode; the push's impulse shows in the momentum."""
    push = Push(start=0.01, duration=0.02, force=(200.0, -100.0, 0.0))
    for oracle in (False, True):
        plant = MujocoPlant(_scenario(), oracle=oracle)
        est = plant.reset()
        applied = []
        for _ in range(60):
            sample = plant.step(_hold(est), (push,))
            est = sample.estimate
            applied.append(sample.push_force_in_world.copy())
            if oracle:
                np.testing.assert_allclose(est.push_force_true_in_world, sample.push_force_in_world)
            else:
                assert est.push_force_true_in_world is None
        applied = np.array(applied)
        inside = np.arange(60) * 0.001
        in_window = (inside >= 0.01 - 1e-9) & (inside < 0.03 - 1e-9)
        np.testing.assert_allclose(applied[in_window], np.tile(push.force, (in_window.sum(), 1)))
        assert np.all(applied[~in_window] == 0.0)
        assert np.all(plant.data.xfrc_applied == 0.0)
        np.testing.assert_allclose(applied.sum(axis=0) * 0.001, push.impulse_Ns, atol=1e-9)


def test_posture_placeholder_stands_and_reports_samples() -> None:
    """The posture-holding placeholder keeps the robot standing on the floor (0.5 s); samples are filled."""
    plant = MujocoPlant(_scenario(), mode="posture")
    est = plant.reset()
    com0 = est.com_in_world.copy()
    for _ in range(500):
        sample = plant.step(_hold(est), ())
        est = sample.estimate
    assert np.linalg.norm(est.com_in_world - com0) < 0.01
    assert sample.illegal_contact is None and sample.failure is None
    assert sample.stance_foot_slip_m < 1e-3 and sample.stance_foot_tilt_rad < 0.01
    assert sample.hip_pitch_rad.shape == (2,) and sample.qpos.shape == (plant.model.nq,)
    assert sample.wbc_solve_us is None


def test_fall_reports_illegal_contact() -> None:
    """Without balance control (posture placeholder) a pushed robot on the rock falls and a non-sole geom
    touching the terrain is reported by name."""
    plant = MujocoPlant(_scenario("rock", "right"), mode="posture")
    est = plant.reset()
    push = Push(start=0.0, duration=0.2, force=(0.0, 150.0, 0.0))
    names = set()
    for _ in range(3000):
        sample = plant.step(_hold(est), (push,))
        est = sample.estimate
        if sample.illegal_contact is not None:
            names.add(sample.illegal_contact)
            break
    assert names, "the robot should have fallen onto the terrain"
    assert all(not n.endswith("right_sole_geom") for n in names)


def test_sensor_noise_is_seeded_and_reaches_the_estimate() -> None:
    """``sim.sensor_noise`` perturbs the measured ground reaction (not the physics' own state), reproducibly
    for a seed; zero noise leaves the measurement equal to the noiseless one."""

    def grf(noise: float, seed: int) -> np.ndarray:
        sc = Scenario(name="t", duration=1.0, sim=SimSpec(sensor_noise=noise), seed=seed)
        plant = MujocoPlant(sc)
        est = plant.reset()
        out = []
        for _ in range(5):
            est = plant.step(_hold(est), ()).estimate
            out.append(est.ground_reaction_force_in_world.copy())
        return np.array(out)

    clean = grf(0.0, 1)
    np.testing.assert_allclose(grf(0.0, 2), clean, atol=1e-6)
    noisy = grf(5.0, 1)
    np.testing.assert_allclose(grf(5.0, 1), noisy, atol=1e-6)
    assert not np.allclose(grf(5.0, 2), noisy)
    deviation = noisy - clean
    assert 0.5 < np.abs(deviation).max() < 100.0


@pytest.mark.parametrize(
    ("terrain", "support", "size"),
    [
        ("floor", "both", None),
        ("floor", "left", (0.25, 0.15)),
        ("lumber", "right", (0.25, 0.02)),
        ("rock", "right", None),
    ],
)
def test_the_estimate_support_is_the_true_footprint(terrain, support, size) -> None:
    """The estimate carries the real footprint; its default 1 cm inset is the whole-body layer's hull."""
    from surena_sim.contacts import small_convex_hull
    from surena_sim.support import SupportInset

    plant = MujocoPlant(_scenario(terrain, support))
    footprint = plant.reset().support
    lo, hi = footprint.bounds()
    if terrain == "rock":
        assert footprint.kind == "point"
    elif size is not None:
        np.testing.assert_allclose(hi - lo, size, atol=2e-3)
    else:  # both feet: the hull of two full soles, 0.25 m long
        assert hi[0] - lo[0] == pytest.approx(0.25, abs=2e-3) and hi[1] - lo[1] > 0.3
    believed = np.concatenate([c.points_in_world[:, :2] for c in plant.believed_contacts()])
    usable = SupportInset()(footprint)
    np.testing.assert_allclose(
        np.sort(usable.vertices_in_world, axis=0), np.sort(small_convex_hull(believed), axis=0), atol=1e-6
    )


def test_knee_range_kept_bent_closed_form() -> None:
    """The knee's range for the joint-limit rows: narrowed on its straight side only, by the floor less the
    rows' margin, never past the standing posture, untouched with a zero floor."""
    from surena_sim.plants.mujoco import knee_range_kept_bent

    kept = knee_range_kept_bent(np.array([-0.05, 2.4]), 0.8, 0.15, 0.05)  # bends positive
    np.testing.assert_allclose(kept, [0.10, 2.4])  # the rows keep q >= 0.10 + 0.05
    kept = knee_range_kept_bent(np.array([-2.4, 0.05]), -0.8, 0.15, 0.05)  # bends negative
    np.testing.assert_allclose(kept, [-2.4, -0.10])
    kept = knee_range_kept_bent(np.array([-0.05, 2.4]), 0.08, 0.15, 0.05)  # stands straighter than 0.15
    np.testing.assert_allclose(kept, [0.03, 2.4])
    kept = knee_range_kept_bent(np.array([0.2, 2.4]), 0.8, 0.15, 0.05)  # the range is already tighter
    np.testing.assert_allclose(kept, [0.2, 2.4])
    np.testing.assert_allclose(knee_range_kept_bent(np.array([-0.05, 2.4]), 0.8, 0.0, 0.05), [-0.05, 2.4])


def test_knees_kept_bent_in_double_support_only() -> None:
    """In double support the layer's joint-limit rows keep both knees ``knee_min_flex_rad`` bent; on one foot
    they keep only the margin from the model's range."""
    for support, expected in (("both", None), ("right", "range")):
        plant = MujocoPlant(_scenario("floor", support))
        m, builder = plant.model, plant.wbc.builder
        gains = plant.wbc.gains
        for side in ("left", "right"):
            joint = m.joint(f"{side}_knee")
            lower = builder.q_lower[joint.dofadr[0] - 6]
            want = (
                gains.knee_min_flex_rad
                if expected is None
                else m.jnt_range[joint.id][0] + gains.limit_margin_rad
            )
            assert lower == pytest.approx(want)


def test_hip_yaws_get_their_own_posture_weight_on_every_stance() -> None:
    """Each leg's hinge most nearly vertical in the start pose (surena3: the two hip yaws, found from the
    joint axes, not the names) weighs ``w_posture_leg_yaw`` in the posture task, the other leg joints
    ``w_posture_legs``, the waist and arms ``w_posture_upper``; ``None`` gives the yaws the legs' weight."""
    import dataclasses

    from surena_sim.scene import leg_yaw_joint

    for terrain, support in (("floor", "both"), ("rock", "right"), ("lumber", "left")):
        plant = MujocoPlant(_scenario(terrain, support))
        m, builder, gains = plant.model, plant.wbc.builder, plant.wbc.gains
        legs = plant.robot_description.leg_joints
        start = plant.scene.make_data()
        yaws = [
            leg_yaw_joint(m, start, plant.robot_description.leg(side).joints) for side in ("left", "right")
        ]
        assert yaws == ["left_hip_yaw", "right_hip_yaw"]
        for j in range(1, m.njnt):
            name, i = m.joint(j).name, m.jnt_dofadr[j] - 6
            want = (
                gains.w_posture_leg_yaw
                if name.endswith("hip_yaw")
                else gains.w_posture_legs
                if name in legs
                else gains.w_posture_upper
            )
            assert builder.posture_weight[i] == want, name
    assert gains.w_posture_leg_yaw != gains.w_posture_legs
    off = MujocoPlant(_scenario("rock", "right"), gains=dataclasses.replace(gains, w_posture_leg_yaw=None))
    hip_yaw = m.joint("right_hip_yaw").dofadr[0] - 6
    assert off.wbc.builder.posture_weight[hip_yaw] == gains.w_posture_legs


def test_the_leg_yaw_joint_follows_the_pose_not_the_name() -> None:
    """Rolled a quarter turn, a hip yaw's axis is horizontal and no longer counts; a hip roll rolled onto
    the vertical does; a hinge 30 deg off the vertical is none (closed form: the world axis, ``xaxis``)."""
    import mujoco

    from surena_sim.scene import leg_yaw_joint

    xml = """<mujoco><worldbody><body name="a"><joint name="yaw" type="hinge" axis="0 0 1"/>
      <geom size="0.1"/><body name="b"><joint name="roll" type="hinge" axis="1 0 0"/><geom size="0.1"/>
      </body></body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    assert leg_yaw_joint(m, d, ("yaw", "roll")) == "yaw"
    # turn body a's frame so that the roll axis (x) points up: rotate -pi/2 about y
    m.body("a").quat[:] = [np.cos(-np.pi / 4), 0.0, np.sin(-np.pi / 4), 0.0]
    mujoco.mj_kinematics(m, d)
    assert leg_yaw_joint(m, d, ("yaw", "roll")) == "roll"
    # 30 deg about y: the yaw axis is 30 deg off the vertical, the roll axis 60 deg
    m.body("a").quat[:] = [np.cos(np.pi / 12), 0.0, np.sin(np.pi / 12), 0.0]
    mujoco.mj_kinematics(m, d)
    assert leg_yaw_joint(m, d, ("yaw", "roll")) is None


def test_com_height_sags_with_the_lean_in_double_support_only() -> None:
    """The plant gives the whole-body layer the robot's own CoM sag in double support and none on one foot;
    the layer's vertical-force target then asks for ``m (g + kp (z0 - sag (1 - cos tilt) - z))``."""
    from surena_sim import robot as rb

    both = MujocoPlant(_scenario("floor", "both"))
    sag = rb.upper_body_sag_m(both.scene.robot_model, robot=both.robot_description)
    assert both.wbc.gains.com_height_sag_m == pytest.approx(sag)
    assert 0.05 < sag < 0.2
    one = MujocoPlant(_scenario("floor", "right"))
    assert one.wbc.gains.com_height_sag_m == 0.0


@pytest.mark.parametrize(
    ("controller", "params", "kept_across"),
    [
        ("cp_mpc", {}, 0.6),  # the default inset: 0.4 of each edge's distance from the strip's middle
        ("cp_mpc", {"support_margin_fraction": 0.2}, 0.8),
        ("cp_mpc", {"support_margin": 0.002}, 1.0 - 0.2),  # 2 mm of each 1 cm half-width
        ("cp_mpc", {"support_margin": 0.0}, 1.0),
        ("ankle_cp", {"support_margin": 0.0}, 1.0),
    ],
)
def test_the_beam_strip_the_whole_body_layer_uses_is_the_controllers_inset(controller, params, kept_across):
    """One inset for both layers: the contact the whole-body QP gets on the beam spans the strip the
    controller plans its CoP in (the runner hands the controller's ``usable_support`` to the plant)."""
    from surena_sim.controller import build_controller
    from surena_sim.plants import make_plant, robot_params_for
    from surena_sim.support import controller_support_inset

    sc = _scenario("lumber", "right")
    robot = robot_params_for(sc)
    ctrl = build_controller(controller, params, robot)
    inset = controller_support_inset(ctrl)
    assert inset is ctrl.usable_support
    plant = make_plant(sc, robot=robot, support_inset=inset)
    footprint = plant.reset().support
    (contact,) = plant.believed_contacts()
    across = np.ptp(contact.points_in_world[:, 1])
    assert across == pytest.approx(kept_across * np.ptp(footprint.vertices_in_world[:, 1]), abs=1e-6)
    # the controller's own usable region has the same width across the beam
    usable = inset(footprint)
    assert across == pytest.approx(np.ptp(usable.vertices_in_world[:, 1]), abs=1e-6)


def test_a_controller_without_an_inset_leaves_the_plant_its_default() -> None:
    from surena_sim.support import SupportInset, controller_support_inset

    assert controller_support_inset(object()) is None
    plant = MujocoPlant(_scenario("lumber", "right"))
    assert isinstance(plant.support_inset, SupportInset)
    assert (plant.support_inset.margin_m, plant.support_inset.max_fraction) == (0.01, 0.4)
