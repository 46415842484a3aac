"""The model adaptation: mass and CoM of the controllers' model from the ankle F/T sensors.

The adaptation is checked against an independent computation: Pinocchio's CoM and mass of the *true*
model, which the adapted (mismatched) model must reproduce from the quasi-static wrench alone; closed loop
on the full body it must recover the mismatch it was given in closed form (``m_trunk / M`` of a trunk
offset, ``1 / mass_scale``).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pinocchio as pin

from surena_sim import robot as rb
from surena_sim.controller import BalanceCommand
from surena_sim.estimation.adaptation import AdaptationGains, ModelAdaptation
from surena_sim.estimation.mismatch import mismatched_pinocchio_model
from surena_sim.plants.mujoco import MujocoPlant
from surena_sim.scenario import MismatchSpec, load_scenario

G = 9.81


def _config(model) -> np.ndarray:
    """A configuration with the base and the trunk rotated (so the offset's frame matters)."""
    q = pin.neutral(model)
    q[2] = 1.0
    rot = pin.rpy.rpyToMatrix(0.05, -0.08, 0.6)
    q[3:7] = pin.Quaternion(rot).coeffs()
    for name, angle in (("waist_pitch", 0.2), ("waist_roll", -0.1), ("right_hip_pitch", -0.3)):
        jid = model.getJointId(name)
        q[model.joints[jid].idx_q] = angle
    return q


def _whole_body_com_shift(trunk_shift_m: float) -> float:
    """Closed form: the whole-body CoM shift [m] of moving the true trunk's CoM by ``trunk_shift_m``."""
    model = rb.pinocchio_model()
    trunk = model.frames[model.getFrameId(rb.TORSO_BODY)].parentJoint
    return trunk_shift_m * float(model.inertias[trunk].mass) / float(sum(i.mass for i in model.inertias))


def _quasi_static_estimate(model, data, q, com_true, mass_true) -> SimpleNamespace:
    """What the F/T sensors give in quiet stance: the weight through the true CoM's ground projection.

    The moment of that wrench about the *model's* CoM is the estimate's measured momentum rate.
    """
    com_model = pin.centerOfMass(model, data, q)
    cop = np.array([com_true[0], com_true[1], 0.0])
    force = np.array([0.0, 0.0, mass_true * G])
    return SimpleNamespace(
        angular_momentum_about_com_in_world=np.zeros(3),
        angular_momentum_rate_about_com_in_world=np.cross(cop - com_model, force),
        ground_reaction_force_in_world=force,
        com_velocity_in_world=np.zeros(3),
    )


def test_adaptation_recovers_the_true_mass_and_horizontal_com_of_the_robot() -> None:
    """A model 6 % too heavy with the trunk CoM 2 cm off: quiet-stance F/T wrenches alone bring the
    model's mass and horizontal CoM to Pinocchio's figures for the true model (to 1e-6 kg, 1e-6 m)."""
    true_model = rb.pinocchio_model()
    true_data = true_model.createData()
    mismatch = MismatchSpec(mass_scale=1.06, com_offset=(0.02, -0.01, 0.005))
    model = mismatched_pinocchio_model(mismatch, true_model).copy()
    data = model.createData()
    q = _config(true_model)
    com_true = pin.centerOfMass(true_model, true_data, q).copy()
    mass_true = float(sum(i.mass for i in true_model.inertias))
    com_before = pin.centerOfMass(model, data, q).copy()
    assert np.linalg.norm(com_before[:2] - com_true[:2]) > 3e-3  # the mismatch is visible
    adaptation = ModelAdaptation(model, rb.TORSO_BODY, G, 0.001)
    torso = model.getFrameId(rb.TORSO_BODY)
    for i in range(8000):
        pin.framesForwardKinematics(model, data, q)
        est = _quasi_static_estimate(model, data, q, com_true, mass_true)
        # the first call only records the momentum (its rate needs two samples)
        assert adaptation.update(est, 0.0, data.oMf[torso].rotation) == (i > 0)
    com_after = pin.centerOfMass(model, data, q)
    assert abs(adaptation.mass_kg - mass_true) < 1e-6
    assert abs(sum(i.mass for i in model.inertias) - mass_true) < 1e-6
    np.testing.assert_allclose(com_after[:2], com_true[:2], atol=1e-6)
    # the trunk's correction is the horizontal part of the offset, scaled by M / m_trunk (closed form)
    trunk_mass = float(model.inertias[model.frames[torso].parentJoint].mass)
    shift = adaptation.com_offset_in_world
    np.testing.assert_allclose(shift, (com_true - com_before)[:2], atol=1e-6)
    assert trunk_mass < 0.3 * mass_true


def test_adaptation_holds_still_while_the_robot_moves() -> None:
    """CoM speed, base rate or angular momentum above the quiet thresholds: the model does not change."""
    model = rb.pinocchio_model().copy()
    data = model.createData()
    q = _config(model)
    adaptation = ModelAdaptation(model, rb.TORSO_BODY, G, 0.001, AdaptationGains())
    levers = [np.array(i.lever) for i in model.inertias]
    com = pin.centerOfMass(model, data, q).copy()
    est = _quasi_static_estimate(model, data, q, com + np.array([0.01, 0.0, 0.0]), 120.0)
    rot = np.eye(3)
    moving = [
        SimpleNamespace(**{**vars(est), "com_velocity_in_world": np.array([0.2, 0.0, 0.0])}),
        SimpleNamespace(**{**vars(est), "angular_momentum_about_com_in_world": np.array([5.0, 0.0, 0.0])}),
    ]
    for e in moving:
        adaptation.update(e, 0.0, rot)
        assert not adaptation.update(e, 0.0, rot)
    assert not adaptation.update(est, 1.0, rot)  # base turning at 1 rad/s
    assert adaptation.mass_scale == 1.0 and not adaptation.com_offset_in_world.any()
    assert all(np.array_equal(a, np.array(i.lever)) for a, i in zip(levers, model.inertias, strict=True))
    assert adaptation.update(est, 0.0, rot)  # quiet again: it adapts
    assert adaptation.mass_scale > 1.0 and adaptation.com_offset_in_world[0] > 0.0


def _hold(est) -> BalanceCommand:
    c = np.asarray(est.com_in_world[:2], dtype=float)
    return BalanceCommand(c.copy(), np.zeros(2), c.copy())


def test_closed_loop_adaptation_finds_the_mismatch_on_the_rock() -> None:
    """Full body on the rock, the controllers' model 5 % heavy with the trunk CoM 1 cm forward: after 1 s of
    stance the adapted mass scale is 1 / 1.05 (0.3 %) and the whole-body CoM correction is the closed form
    -0.01 m_trunk / M (within 0.3 mm); the estimate's horizontal CoM error falls below 0.3 mm (2 mm without
    the adaptation)."""
    sc = load_scenario(
        "quiet-stance",
        [
            'terrain.kind="rock"',
            'stance.support="right"',
            "mismatch.mass_scale=1.05",
            "mismatch.com_offset=[0.01, 0.0, 0.0]",
        ],
    )
    plant = MujocoPlant(sc)
    assert plant.adaptation is not None
    est = plant.reset()
    for _ in range(1000):
        sample = plant.step(_hold(est), ())
        est = sample.estimate
    ad = plant.adaptation
    assert abs(ad.mass_scale * 1.05 - 1.0) < 3e-3, ad.mass_scale
    # the estimate carries the adapted model's mass (what cp_mpc's plan follows): the simulated robot's
    true_mass = plant.true_robot.mass_kg  # the simulated robot's, from the MuJoCo model
    assert abs(est.model_mass_kg / true_mass - 1.0) < 3e-3, (est.model_mass_kg, true_mass)
    assert abs(plant.robot.mass_kg / true_mass - 1.05) < 1e-9  # the controllers' model as built: 5 % heavy
    assert abs(ad.com_offset_in_world[0] - _whole_body_com_shift(-0.01)) < 3e-4, ad.com_offset_in_world
    assert abs(ad.com_offset_in_world[1]) < 3e-4
    horizontal = np.linalg.norm(est.com_in_world[:2] - plant.true_state.com_in_world[:2])
    assert horizontal < 3e-4, horizontal
    # without the adaptation the estimate keeps the model's CoM error
    sc_off = load_scenario(
        "quiet-stance",
        [
            'terrain.kind="rock"',
            'stance.support="right"',
            "mismatch.com_offset=[0.01, 0.0, 0.0]",
            "estimator.adapt_model=false",
        ],
    )
    plant_off = MujocoPlant(sc_off)
    assert plant_off.adaptation is None
    est = plant_off.reset()
    for _ in range(200):
        sample = plant_off.step(_hold(est), ())
        est = sample.estimate
    horizontal = np.linalg.norm(est.com_in_world[:2] - plant_off.true_state.com_in_world[:2])
    assert horizontal > 1.5e-3, horizontal


def test_adapt_time_constant_sets_how_fast_the_offset_is_found() -> None:
    """``[estimator] adapt_time_constant`` is the CoM integrator's time constant: on the rock with a 1 cm
    trunk CoM error, after 0.15 s of stance a 0.05 s constant has found most of the closed-form correction
    and a 0.5 s constant much less (a first-order filter: 1 - exp(-3) against 1 - exp(-0.3))."""
    found = {}
    for tau in (0.05, 0.5):
        sc = load_scenario(
            "quiet-stance",
            [
                'terrain.kind="rock"',
                'stance.support="right"',
                "mismatch.com_offset=[0.01, 0.0, 0.0]",
                f"estimator.adapt_time_constant={tau}",
            ],
        )
        plant = MujocoPlant(sc)
        assert plant.adaptation is not None
        assert plant.adaptation.gains.com_time_constant_s == tau
        est = plant.reset()
        for _ in range(150):
            est = plant.step(_hold(est), ()).estimate
        found[tau] = float(plant.adaptation.com_offset_in_world[0])
    closed_form = _whole_body_com_shift(-0.01)
    assert found[0.05] / closed_form > 0.8, found
    assert found[0.5] / closed_form < 0.45, found
