"""The ``lipm`` plant: the paper's abstract LIPM + flywheel model, taking balance commands directly.

Per horizontal axis, with the CMP ``cmp_x = p_x + Hdot_y / Fz``, ``cmp_y = p_y - Hdot_x / Fz`` and
``Fz = m g``::

    m cddot = GRF_xy + F_ext,   GRF_xy = m omega^2 (c - cmp),   GRF_z = m g   (CoM at constant height z)
    dH/dt = Hdot (the applied flywheel torque),   dtheta/dt = H / I

As in the paper's MATLAB model, the command's CoP and flywheel torque are applied directly, held over each
control period, except that the CoP is clipped to the support polygon (a real foot cannot push outside it)
and the torque to the robot's flywheel torque limit (``robot.flywheel``: per axis for a box, scaled along
its direction for a disc). With the CMP and the push constant over a sub-step
the CoM motion has a closed form (``cmp + F/(m omega^2) + a e^{omega t} + b e^{-omega t}``), so the
integration is exact; sub-steps of ``scenario.sim.timestep`` are split at push start and end times, so the
pushes (``surena_sim.scenario.push_force_at``, only inside their windows) are integrated exactly too.

The flywheel: momentum ``H = [H_x, H_y]`` (about the CoM, world axes) and angle ``theta = [roll, pitch]``,
inertia ``robot.flywheel_inertia_kgm2`` per axis. Failures (``PlantSample.failure``): a flywheel angle past
the robot's flywheel angle limit (``robot.flywheel``: per axis for a box, the lean's magnitude for a disc;
the upper body hits its joint limit), the capture point more than
:data:`FELL_CP_DISTANCE_M` outside the support polygon (the robot has fallen: no flywheel or foot could
bring it back), or a non-finite state.
"""

from __future__ import annotations

import itertools
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from surena_sim.controller import BalanceCommand, Controller
from surena_sim.plants.base import PlantSample
from surena_sim.scenario import Push, Scenario, push_force_at
from surena_sim.state import RobotParams, StateEstimate
from surena_sim.support import SupportPolygon

_LOG = logging.getLogger(__name__)

FELL_CP_DISTANCE_M = 0.5
"""The CP this far outside the support polygon counts as a fall, in [m] (the flywheel's whole capacity,
d_fw ~ 0.085 m, is far smaller)."""


class LipmPlant:
    """The abstract LIPM + flywheel model as a :class:`~surena_sim.plants.base.Plant`.

    Args:
        scenario: the scenario (its ``sim.timestep`` and pushes are used).
        robot: reduced-model parameters (mass, CoM height, flywheel inertia, limits).
        support: support polygon of the stance (from the scene geometry).
        control_period_s: simulated time one ``step`` advances, in [s] (a multiple of the timestep).
        oracle: fill ``StateEstimate.push_force_true_in_world`` (for oracle controllers only).

    """

    name = "lipm"

    def __init__(
        self,
        scenario: Scenario,
        robot: RobotParams,
        support: SupportPolygon,
        control_period_s: float,
        oracle: bool = False,
    ) -> None:
        timestep = float(scenario.sim.timestep)
        if not timestep > 0 or not control_period_s > 0:
            raise ValueError(
                f"LipmPlant: timestep and control period must be > 0, got {timestep}, {control_period_s}"
            )
        self.scenario = scenario
        self.robot = robot
        self.support = support
        self.control_period_s = float(control_period_s)
        self.n_substeps = max(1, round(control_period_s / timestep))
        self.timestep_s = self.control_period_s / self.n_substeps
        self.oracle = oracle
        self.nominal_com_height_m = float(support.height_m + robot.com_height_m)
        self.omega = robot.omega_radps
        self.fz = robot.weight_N
        self.inertia = np.asarray(robot.flywheel_inertia_kgm2, dtype=float)
        self._inertia_xy = tuple(float(i) for i in self.inertia[:2])
        self.limits = robot.flywheel
        self.reset()

    # --- state ----------------------------------------------------------------------------------------

    def reset(self) -> StateEstimate:
        """Stand at rest with the CoM above the support centre; returns the first estimate."""
        self._k = 0
        self.com = self.support.center_in_world.astype(float).copy()
        self.vel = np.zeros(2)
        self.cop = self.com.copy()
        self.torque = np.zeros(2)  # applied [Hdot_x, Hdot_y]
        self.momentum = np.zeros(2)  # [H_x, H_y]
        self.angle = np.zeros(2)  # [roll, pitch]
        return self._estimate(push_force_at(self.scenario.pushes, 0.0))

    @property
    def time_s(self) -> float:
        """Simulated time, in [s]."""
        return self._k * self.control_period_s

    def cmp(self) -> np.ndarray:
        """CMP of the applied CoP and torque, shape ``(2,)`` in [m]."""
        return np.array([self.cop[0] + self.torque[1] / self.fz, self.cop[1] - self.torque[0] / self.fz])

    def _estimate(self, next_push: np.ndarray) -> StateEstimate:
        m, w = self.robot.mass_kg, self.omega
        cmp = self.cmp()
        grf = np.array([*(m * w * w * (self.com - cmp)), self.fz])
        z = self.nominal_com_height_m
        return StateEstimate(
            time_s=self.time_s,
            com_in_world=np.array([self.com[0], self.com[1], z]),
            com_velocity_in_world=np.array([self.vel[0], self.vel[1], 0.0]),
            linear_momentum_in_world=np.array([m * self.vel[0], m * self.vel[1], 0.0]),
            angular_momentum_about_com_in_world=np.array([self.momentum[0], self.momentum[1], 0.0]),
            angular_momentum_rate_about_com_in_world=np.array([self.torque[0], self.torque[1], 0.0]),
            capture_point_in_world=self.com + self.vel / w,
            cop_in_world=self.cop.copy(),
            cmp_in_world=cmp,
            ground_reaction_force_in_world=grf,
            support=self.support,
            omega_radps=w,
            torso_tilt_in_world=self.angle.copy(),
            torso_tilt_rate_in_world=self.momentum / self.inertia,
            push_force_true_in_world=np.asarray(next_push, dtype=float).copy() if self.oracle else None,
        )

    # --- one control period ---------------------------------------------------------------------------

    def step(self, command: BalanceCommand, pushes: tuple[Push, ...]) -> PlantSample:
        """Apply ``command`` (CoP clipped to the polygon, torque to the limit) over one control period."""
        self.cop = self.support.closest_point(np.asarray(command.cop_ref_in_world, dtype=float)[:2])
        self.torque = self.limits.clip_torque(np.asarray(command.flywheel_torque_ref, dtype=float)[:2])
        cmp_x, cmp_y = self.cmp().tolist()
        t0 = self.time_s
        impulse = np.zeros(3)
        # the state as Python floats while it is integrated (numpy's per-call overhead dominated here)
        state = (*self.com.tolist(), *self.vel.tolist(), *self.angle.tolist(), *self.momentum.tolist())
        torque = self.torque.tolist()
        for j in range(self.n_substeps):
            a, b = t0 + j * self.timestep_s, t0 + (j + 1) * self.timestep_s
            cuts = sorted({a, b, *(x for p in pushes for x in (p.start, p.end) if a < x < b)})
            for lo, hi in itertools.pairwise(cuts):
                force = push_force_at(pushes, 0.5 * (lo + hi))
                impulse += force * (hi - lo)
                fx, fy, _ = force.tolist()
                state = self._advance_state(state, hi - lo, (cmp_x, cmp_y), torque, (fx, fy))
        self.com = np.array(state[0:2])
        self.vel = np.array(state[2:4])
        self.angle = np.array(state[4:6])
        self.momentum = np.array(state[6:8])
        self._k += 1
        estimate = self._estimate(push_force_at(pushes, self.time_s))
        return PlantSample(
            estimate=estimate,
            push_force_in_world=impulse / self.control_period_s,
            hip_pitch_rad=np.array([self.angle[1], self.angle[1]]),
            torso_tilt_rad=float(np.linalg.norm(self.angle)),
            flywheel_angle_rad=self.angle.copy(),
            failure=self._failure(estimate),
        )

    def _advance_state(
        self,
        state: tuple[float, ...],
        dt: float,
        cmp: tuple[float, float],
        torque: list[float],
        force_xy: tuple[float, float],
    ) -> tuple[float, ...]:
        """Exact integration over ``dt`` with the CMP, torque and push held, on Python floats.

        ``state``: ``(c_x, c_y, v_x, v_y, roll, pitch, H_x, H_y)``; returns the state after ``dt``.
        """
        w = self.omega
        mww = self.robot.mass_kg * w * w
        # numpy's cosh / sinh (its own SIMD kernels: math.cosh rounds differently in the last bit)
        ch, sh = float(np.cosh(w * dt)), float(np.sinh(w * dt))
        out = [0.0] * 8
        for k in (0, 1):
            c, v = state[k], state[2 + k]
            eq = cmp[k] - force_xy[k] / mww  # equilibrium of cddot = w^2 (c - eq)
            x = c - eq
            out[k] = eq + x * ch + v / w * sh
            out[2 + k] = x * w * sh + v * ch
            tau, mom = torque[k], state[6 + k]
            out[4 + k] = state[4 + k] + (mom * dt + 0.5 * tau * dt * dt) / self._inertia_xy[k]
            out[6 + k] = mom + tau * dt
        return tuple(out)

    def _advance(self, dt: float, cmp: np.ndarray, force_xy: np.ndarray) -> None:
        """Exact integration over ``dt`` with the CMP, torque and push held."""
        state = (*self.com.tolist(), *self.vel.tolist(), *self.angle.tolist(), *self.momentum.tolist())
        state = self._advance_state(
            state, dt, tuple(np.asarray(cmp, dtype=float).tolist()), self.torque.tolist(), tuple(force_xy)
        )
        self.com, self.vel = np.array(state[0:2]), np.array(state[2:4])
        self.angle, self.momentum = np.array(state[4:6]), np.array(state[6:8])

    def _failure(self, estimate: StateEstimate) -> str | None:
        values = (*self.com.tolist(), *self.vel.tolist(), *self.momentum.tolist(), *self.angle.tolist())
        if not all(math.isfinite(v) for v in values):
            return "non-finite state"
        ratio = self.limits.angle_ratio(self.angle)
        if ratio > 1.0:
            return (
                f"flywheel past its angle limit ({ratio:.3f} x the {self.limits.angle_shape} limit, "
                f"roll {self.angle[0]:+.2f} rad, pitch {self.angle[1]:+.2f} rad)"
            )
        if self.support.distance_outside(estimate.capture_point_in_world) > FELL_CP_DISTANCE_M:
            return f"fell: capture point more than {FELL_CP_DISTANCE_M} m outside the support"
        return None


@dataclass
class LipmRun:
    """A closed-loop run on the lipm plant (arrays over control periods, first row the initial state).

    Attributes:
        time_s: shape ``(K,)``.
        com, cp, cop, cmp: shape ``(K, 2)`` in [m] (measured).
        torque: applied flywheel torque ``[Hdot_x, Hdot_y]``, shape ``(K, 2)`` in [N m].
        torque_cmd: commanded flywheel torque, shape ``(K, 2)`` in [N m] (row 0 zero).
        cop_cmd: commanded CoP, shape ``(K, 2)`` in [m] (row 0 the initial CoP).
        velocity: CoM velocity, shape ``(K, 2)`` in [m/s].
        flywheel_angle: ``[roll, pitch]``, shape ``(K, 2)`` in [rad].
        solve_us: MPC solve times of the ticks that solved, in [us].
        diagnostics: the controller's diagnostics of each tick that returned them.
        failure: the first plant failure, or ``None``.
        support: the support polygon.
        xi_ref: the CP reference (the support centre), shape ``(2,)``.

    """

    time_s: np.ndarray
    com: np.ndarray
    cp: np.ndarray
    cop: np.ndarray
    cmp: np.ndarray
    torque: np.ndarray
    torque_cmd: np.ndarray
    cop_cmd: np.ndarray
    velocity: np.ndarray
    flywheel_angle: np.ndarray
    solve_us: list[float]
    diagnostics: list[dict[str, float]] = field(repr=False)
    failure: str | None
    support: SupportPolygon
    xi_ref: np.ndarray

    def final_cp_error_m(self) -> float:
        """``|xi - xi_ref|`` at the end, in [m]."""
        return float(np.linalg.norm(self.cp[-1] - self.xi_ref))

    def recovered(
        self, cp_tol_m: float = 0.02, vel_tol_mps: float = 0.05, angle_tol_rad: float = 0.1
    ) -> bool:
        """No failure, and at the end ``|xi - xi_ref| < 0.02 m``, ``|v| < 0.05 m/s``, flywheel < 0.1 rad."""
        return (
            self.failure is None
            and self.final_cp_error_m() < cp_tol_m
            and float(np.linalg.norm(self.velocity[-1])) < vel_tol_mps
            and float(np.linalg.norm(self.flywheel_angle[-1])) < angle_tol_rad
        )


def simulate(
    plant: LipmPlant,
    controller: Controller,
    pushes: tuple[Push, ...],
    duration_s: float,
    stop_on_failure: bool = True,
    on_tick: Callable[[float, BalanceCommand], None] | None = None,
) -> LipmRun:
    """Run the closed loop on the lipm plant and return the run.

    ``plant.reset()``, ``controller.reset``, then per control period the controller at its own rate
    (command held in between) and ``plant.step``. A small stand-alone loop for tests and
    benchmarks (the package's runner is the full version).
    """
    estimate = plant.reset()
    controller.reset(estimate)
    n = round(duration_s / plant.control_period_s)
    call_period = 1.0 / float(controller.rate_hz)
    next_call = 0.0
    rows: dict[str, list[np.ndarray]] = {
        k: [] for k in ("com", "cp", "cop", "cmp", "tq", "tqc", "copc", "vel", "ang")
    }

    def record(est: StateEstimate, cmd: BalanceCommand | None, angle: np.ndarray) -> None:
        rows["com"].append(est.com_in_world[:2].copy())
        rows["cp"].append(np.asarray(est.capture_point_in_world).copy())
        rows["cop"].append(np.asarray(est.cop_in_world).copy())
        rows["cmp"].append(np.asarray(est.cmp_in_world).copy())
        rows["tq"].append(np.asarray(est.angular_momentum_rate_about_com_in_world)[:2].copy())
        rows["tqc"].append(np.zeros(2) if cmd is None else np.asarray(cmd.flywheel_torque_ref).copy())
        rows["copc"].append(
            np.asarray(est.cop_in_world).copy() if cmd is None else np.asarray(cmd.cop_ref_in_world)
        )
        rows["vel"].append(est.com_velocity_in_world[:2].copy())
        rows["ang"].append(angle.copy())

    times = [estimate.time_s]
    record(estimate, None, np.zeros(2))
    solve_us: list[float] = []
    diags: list[dict[str, float]] = []
    failure = None
    command: BalanceCommand | None = None
    for _ in range(n):
        if command is None or estimate.time_s >= next_call - 1e-9:
            command = controller.step(estimate)
            next_call += call_period
            if command.diagnostics:
                diags.append(dict(command.diagnostics))
                if "solve_us" in command.diagnostics:
                    solve_us.append(float(command.diagnostics["solve_us"]))
            if on_tick is not None:
                on_tick(estimate.time_s, command)
        sample = plant.step(command, pushes)
        estimate = sample.estimate
        times.append(estimate.time_s)
        record(estimate, command, sample.flywheel_angle_rad)
        if sample.failure is not None and failure is None:
            failure = sample.failure
            if stop_on_failure:
                break
    arr = {k: np.array(v) for k, v in rows.items()}
    return LipmRun(
        time_s=np.array(times),
        com=arr["com"],
        cp=arr["cp"],
        cop=arr["cop"],
        cmp=arr["cmp"],
        torque=arr["tq"],
        torque_cmd=arr["tqc"],
        cop_cmd=arr["copc"],
        velocity=arr["vel"],
        flywheel_angle=arr["ang"],
        solve_us=solve_us,
        diagnostics=diags,
        failure=failure,
        support=plant.support,
        xi_ref=plant.support.center_in_world.copy(),
    )
