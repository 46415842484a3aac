"""Small stand-ins for a plant and a controller, so the runner's logic is tested without the simulators.

FakeLipmPlant: the LIPM per horizontal axis (no flywheel), CoP = the commanded CoP clipped to a rectangle
foot, integrated with forward Euler at 1 ms. FakeCpController: CP feedback through the CoP,
``p = ref + gain (xi - ref)``. Knobs make it fall, slip, raise or go NaN on purpose.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from surena_sim.controller import BalanceCommand, cmp_from_cop_and_torque
from surena_sim.plants.base import PlantSample
from surena_sim.scenario import Scenario, push_force_at
from surena_sim.state import RobotParams, StateEstimate
from surena_sim.support import SupportPolygon


@dataclass
class FakeLipmPlant:
    scenario: Scenario
    robot: RobotParams = field(default_factory=RobotParams.table_i)
    control_period_s: float = 0.001
    name: str = "fake"
    foot_half_length_m: float = 0.125
    foot_half_width_m: float = 0.075
    illegal_contact_at_s: float | None = None
    slip_rate_mps: float = 0.0
    nan_at_s: float | None = None
    drop_com_at_s: float | None = None

    def __post_init__(self) -> None:
        self.nominal_com_height_m = self.robot.com_height_m
        self.support = SupportPolygon.rectangle(
            np.zeros(2), 2 * self.foot_half_length_m, 2 * self.foot_half_width_m
        )

    def _estimate(self) -> StateEstimate:
        omega = self.robot.omega_radps
        com = np.array([self.c[0], self.c[1], self.z])
        vel = np.array([self.v[0], self.v[1], self.vz])
        weight = self.robot.weight_N
        return StateEstimate(
            time_s=self.t,
            com_in_world=com,
            com_velocity_in_world=vel,
            linear_momentum_in_world=self.robot.mass_kg * vel,
            angular_momentum_about_com_in_world=np.zeros(3),
            angular_momentum_rate_about_com_in_world=np.zeros(3),
            capture_point_in_world=self.c + self.v / omega,
            cop_in_world=self.p.copy(),
            cmp_in_world=cmp_from_cop_and_torque(self.p, np.zeros(2), weight),
            ground_reaction_force_in_world=np.array([0.0, 0.0, weight]),
            support=self.support,
            omega_radps=omega,
        )

    def reset(self) -> StateEstimate:
        self.t = 0.0
        self.c = np.zeros(2)
        self.v = np.zeros(2)
        self.p = np.zeros(2)
        self.z = self.robot.com_height_m
        self.vz = 0.0
        self.slip = 0.0
        return self._estimate()

    def step(self, command: BalanceCommand, pushes: tuple) -> PlantSample:
        omega2 = self.robot.omega_radps**2
        h = self.scenario.sim.timestep
        steps = round(self.control_period_s / h)
        force_sum = np.zeros(3)
        lim = np.array([self.foot_half_length_m, self.foot_half_width_m])
        self.p = np.clip(np.asarray(command.cop_ref_in_world, dtype=float), -lim, lim)
        for _ in range(steps):
            force = push_force_at(pushes, self.t)
            force_sum += force
            acc = omega2 * (self.c - self.p) + force[:2] / self.robot.mass_kg
            self.c = self.c + h * self.v
            self.v = self.v + h * acc
            self.t = round(self.t + h, 12)
        if self.drop_com_at_s is not None and self.t >= self.drop_com_at_s:
            self.vz -= 9.81 * self.control_period_s
            self.z += self.vz * self.control_period_s
        self.slip += self.slip_rate_mps * self.control_period_s
        if self.nan_at_s is not None and self.t >= self.nan_at_s:
            self.c = np.array([np.nan, np.nan])
        illegal = (
            "torso" if self.illegal_contact_at_s is not None and self.t >= self.illegal_contact_at_s else None
        )
        return PlantSample(
            estimate=self._estimate(),
            push_force_in_world=force_sum / steps,
            hip_pitch_rad=np.array([0.01, -0.02]),
            torso_tilt_rad=0.0,
            flywheel_angle_rad=np.zeros(2),
            stance_foot_slip_m=self.slip,
            illegal_contact=illegal,
            wbc_solve_us=50.0,
            qpos=None,
        )


@dataclass
class FakeCpController:
    gain: float = 3.0
    rate_hz: float = 100.0
    wants_oracle: bool = False
    raise_at_s: float | None = None
    calls: int = 0

    def reset(self, estimate: StateEstimate) -> None:
        self.calls = 0

    def step(self, estimate: StateEstimate) -> BalanceCommand:
        self.calls += 1
        if self.raise_at_s is not None and estimate.time_s >= self.raise_at_s:
            raise RuntimeError("solver exploded")
        ref = estimate.support.center_in_world
        cop = ref + self.gain * (estimate.capture_point_in_world - ref)
        return BalanceCommand(cop, np.zeros(2), cop.copy(), {"solve_us": 100.0 + self.calls % 7})


def test_fake_plant_free_fall_of_the_cp_matches_the_lipm_solution():
    """Independent check of the fake: with the CoP held at 0, x(t) = x0 cosh(omega t) for x0 = 1 mm."""
    from surena_sim.scenario import load_scenario

    plant = FakeLipmPlant(load_scenario("quiet-stance", ["sim.plant=lipm"]))
    plant.reset()
    plant.c = np.array([0.001, 0.0])
    cmd = BalanceCommand(np.zeros(2), np.zeros(2), np.zeros(2))
    for _ in range(500):
        plant.step(cmd, ())
    omega = plant.robot.omega_radps
    assert abs(plant.c[0] - 0.001 * np.cosh(omega * 0.5)) < 0.01 * 0.001 * np.cosh(omega * 0.5)
