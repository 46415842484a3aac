"""``cp_mpc``: the paper's capture-point MPC (ankle + hip strategies) on the LIPM + flywheel model.

Per horizontal axis (the axes decouple) a condensed QP over the horizon (``model.py``, ``qp.py``) plans
the CoP rate and the flywheel-torque rate; its first step is applied and it is re-solved every
``resolve_period`` seconds (receding horizon) on a persistent, warm-started ProxQP workspace per axis.

Axis pairing: the sagittal (x) CP is moved by ``Hdot_y`` (``cmp_x = p_x + Hdot_y / Fz``), the lateral (y) CP
by ``Hdot_x`` with ``cmp_y = p_y - Hdot_x / Fz``. The x-axis model's torque state is ``Hdot_y``, its flywheel
states the momentum about y and the pitch; the y-axis model's torque state is ``-Hdot_x``, its flywheel
states ``-H_x`` and ``-roll``. Per-axis parameters are tuples ``(x axis, y axis)`` of the CP axis.

Formulations:

- default (``paper = false``): the flywheel momentum and angle are states, ``|theta| <= flywheel_angle_limit``
  over the horizon and a cost pulls them back to zero, so the plan itself brings the torso upright after a
  hip-strategy recovery; a fine first step growing geometrically over the horizon (``first_step``); the
  terminal condition asks the plan to end at rest (``"capturable"``, see ``qp.py``); the estimated push
  decays over the horizon with time constant ``push_decay``; an extra re-solve is triggered when the push
  estimate changes by more than ``push_resolve_threshold``; a CoP-centring weight ``w_cop`` makes the plan
  unique (the Table I cost leaves the CoP path almost free); the plan's last CoP keeps
  ``terminal_cop_margin`` inside the usable support; the CP and torque-rate weights are this package's, not
  Table I's (``DEFAULT_W_CP``, ``DEFAULT_W_TORQUE_RATE``). On the lipm plant it recovers 0.05 s pushes up to
  0.945-0.95 of the analytic bound on the rock (point contact), 0.90-0.92 on the beam and the floor, where
  the support's safety inset costs most of the rest (the paper's terminal equalities with 0.05 s steps and
  the push over one step: ~0.81-0.83 on the rock).
- ``paper = true``: the paper's formulation: no flywheel states or angle limits, uniform steps of ``step``
  (0.05 s), terminal equalities ``xi_N = c_N = p_N = xi_ref``, ``Hdot_N = 0`` (softened only by heavily
  weighted slacks, to stay solvable), the push held over the first step only (the paper's ``mu``), no
  event-triggered re-solve. The torque bound is kept (NOTES erratum 4).

Push: ``oracle = false`` (default) estimates it from momentum balance (``surena_sim.disturbance``);
``oracle = true`` reads the true push (for comparison only; the runner then fills it). How the estimate is
carried over the horizon (NOTES erratum 8): a push is not known to persist, so by default the current
estimate decays as ``exp(-t / push_decay)`` (``push_model = "decay"``, 0.05 s: one typical push duration
of impulse is expected); ``"first_step"`` holds it over the first step only (the paper), ``"hold"`` over
the whole horizon (pessimistic). Re-solving every 10 ms corrects the guess as the estimate changes.

Every solve's status is checked: a failed warm ProxQP solve falls back to a cold solve (daqp when installed,
else ProxQP from scratch), then to following the last plan; the counts and the slack used are in the
diagnostics (``solve_us``, ``iterations``, ``slack``, ``angle_slack_rad``, ``slack_used``, ``status``: 0 warm,
1 cold fallback, 2 failed).

Between solves the command follows the plan: CoP and torque are interpolated along the planned
piecewise-linear trajectories, at the middle of the period the command will be held (``rate_hz`` may exceed
the re-solve rate; the default 1 kHz matches the control loop).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from surena_controllers.cp_mpc.model import (
    PUSH_MODELS,
    AxisModel,
    Prediction,
    build_prediction,
    horizon_steps,
)
from surena_controllers.cp_mpc.model import H as H_STATE
from surena_controllers.cp_mpc.qp import (
    TERMINALS,
    AxisLimits,
    AxisPlan,
    AxisQp,
    AxisWeights,
    ProxQpWorkspace,
    QpData,
)

from surena_sim.controller import BalanceCommand, BalanceController
from surena_sim.disturbance import PushEstimator
from surena_sim.flywheel import MIN_SPLIT_RAD, SHAPES, FlywheelLimits
from surena_sim.state import RobotParams, StateEstimate
from surena_sim.stress.bound import best_split
from surena_sim.support import (
    DEFAULT_SUPPORT_MARGIN_FRACTION,
    DEFAULT_SUPPORT_MARGIN_M,
    SupportInset,
    SupportPolygon,
    check_inset,
)

_LOG = logging.getLogger(__name__)

AXES = ("x", "y")
SLACK_REPORT_THRESHOLD = 1e-3
SPLIT_HOLD_ANGLE_RATIO = 0.2
"""The split is held while the upper-body tilt exceeds this fraction of its limit."""
PUSH_EVENT_GAP_S = 0.1
"""A push estimate below ``push_resolve_threshold`` for this long ends a push event, in [s]."""
PUSH_OVER_FILTER_S = 0.1
"""Time constant of :class:`PushOver`'s low-pass of the push estimate, in [s]."""
CP_INSIDE_MIN_SPAN = 4.0
"""The CP-inside rows bound an axis whose usable support spans at least this many ``cp_inside_margin``."""
PAPER_W_CP = (1.0, 1.0)
PAPER_W_TORQUE_RATE = (3.0, 1.0)
"""Table I's CP and torque-rate weights (``alpha_1 / alpha_5``, ``alpha_2 / alpha_6``), SI."""
DEFAULT_W_CP = (1e6, 1e6)
DEFAULT_W_TORQUE_RATE = (1.0, 0.1)
"""The default formulation's CP and torque-rate weights. With Table I's, next to the flywheel-angle weights
(3e5 / 1e5 per rad^2) a CP error of 0.1 m cost less than 1 mrad of lean and a torque rate of 1 N m/s more than
0.1 m: after a large push the plan returned the flywheel first and left the CP on the support's edge for
seconds (the end-state checks failed: lipm floor 0 deg from 1260 N, 0.88 of the bound). These make the CP's
return and the torso's comparable and let the torque move (with ``w_cop`` raised as much, for the QP's
conditioning: lipm floor 1260 N settles in 2.9 s instead of 4.25 s). The sagittal torque rate keeps a third
of Table I's weight: 0.3 let the full body's pitch torque jerk enough to roll the stance foot on the beam
(lumber 22.5 deg, 900 N: foot tilt 0.1 rad; 1 and 3 recover it), and 3 left the torso tilted after a forward
push on the rock (740 N). The torque-rate weights are for Table I's mass;
:meth:`CpMpcParams.torque_rate_weights` scales them to the robot's. The CP weight was 1e5 until the twelfth
session: with it, a CP that the full body left 4 mm inside the usable heel edge with the torso 0.3 rad back
stayed there (the floor's 135 / 225 deg pushes ended 0.117 m off): the plan returned the torso first (its
angle cost 3e5 / rad^2) and took the CP past the edge meanwhile, the body did not return the torso as
planned, and every re-solve planned the same; 1e6 plans the CP back inward from the first step."""


@dataclass
class PushEvent:
    """The impulse of the push being sensed, whose direction chooses the split of disc-shaped limits.

    The estimate is integrated while its horizontal magnitude exceeds ``threshold_N``; an estimate below it
    for ``gap_s`` ends the event (the next loud sample starts a new one). The direction of the impulse, not
    of the latest sample, is the push's: the decaying tail of an estimate (its axes decay at different rates
    and pick up the recovery's own momentum error) points anywhere, and a split taken from it can hand the
    angle budget to the axis that needs none.

    Attributes:
        threshold_N: loudness threshold of the estimate, in [N].
        gap_s: quiet time that ends an event, in [s].
        impulse_Ns: the event's horizontal impulse so far, shape ``(2,)`` in [N s] (world x, y).
        loud: whether the latest estimate exceeded ``threshold_N``.

    """

    threshold_N: float
    gap_s: float = PUSH_EVENT_GAP_S
    impulse_Ns: np.ndarray = field(default_factory=lambda: np.zeros(2), init=False)
    loud: bool = field(default=False, init=False)
    _last_loud_s: float = field(default=-math.inf, init=False, repr=False)
    _last_t_s: float | None = field(default=None, init=False, repr=False)

    def reset(self) -> None:
        """Forget every event."""
        self.impulse_Ns = np.zeros(2)
        self.loud = False
        self._last_loud_s = -math.inf
        self._last_t_s = None

    def update(self, t_s: float, force_in_world: np.ndarray) -> bool:
        """Add the estimate at ``t_s`` [s] (shape ``(>=2,)`` in [N]); return (and keep) whether it is loud."""
        dt = 0.0 if self._last_t_s is None else max(t_s - self._last_t_s, 0.0)
        self._last_t_s = t_s
        horizontal = np.asarray(force_in_world, dtype=float)[:2]
        self.loud = float(np.hypot(horizontal[0], horizontal[1])) > self.threshold_N
        if not self.loud:
            return False
        if t_s - self._last_loud_s > self.gap_s:
            self.impulse_Ns = np.zeros(2)
        # a loud first sample (dt = 0) still gives the impulse its direction
        self.impulse_Ns = self.impulse_Ns + horizontal * max(dt, 1e-6)
        self._last_loud_s = t_s
        return True


@dataclass
class PushOver:
    """Whether a push is over: its estimate, low-passed, below a threshold for a while.

    The per-sample estimate of a robot with noisy sensors and a model error crosses a loudness threshold now
    and then long after the push (the realistic set: 20-35 N peaks for seconds, about 10 N on average); the
    low-passed vector stays below it.

    Attributes:
        threshold_N: the low-passed estimate's magnitude below which the push is quiet, in [N].
        after_s: quiet time after which the push is over, in [s].
        filter_s: time constant of the first-order low-pass, in [s].
        force_in_world: the low-passed horizontal estimate, shape ``(2,)`` in [N].

    """

    threshold_N: float
    after_s: float
    filter_s: float = PUSH_OVER_FILTER_S
    force_in_world: np.ndarray = field(default_factory=lambda: np.zeros(2), init=False)
    _last_loud_s: float = field(default=-math.inf, init=False, repr=False)
    _last_t_s: float | None = field(default=None, init=False, repr=False)

    def reset(self) -> None:
        """Forget every push."""
        self.force_in_world = np.zeros(2)
        self._last_loud_s = -math.inf
        self._last_t_s = None

    def update(self, t_s: float, force_in_world: np.ndarray) -> bool:
        """Add the estimate at ``t_s`` [s] (shape ``(>=2,)`` in [N]); return whether a push is over.

        ``False`` before the first push (nothing to be over), during it and for ``after_s`` after it.
        """
        dt = 0.0 if self._last_t_s is None else max(t_s - self._last_t_s, 0.0)
        self._last_t_s = t_s
        gain = min(1.0, dt / self.filter_s) if dt > 0.0 else 1.0
        horizontal = np.asarray(force_in_world, dtype=float)[:2]
        self.force_in_world = self.force_in_world + gain * (horizontal - self.force_in_world)
        if math.hypot(float(self.force_in_world[0]), float(self.force_in_world[1])) > self.threshold_N:
            self._last_loud_s = t_s
        return math.isfinite(self._last_loud_s) and t_s - self._last_loud_s >= self.after_s


def _table_i_mass_scale(robot: RobotParams) -> float:
    """Return ``(98 kg / robot.mass_kg)^2``, the factor on the weights set for Table I's mass.

    Torques and momenta scale with the mass, so their weights scale with its inverse square.
    """
    return (RobotParams.table_i().mass_kg / robot.mass_kg) ** 2


def _for_mass(weights: tuple[float, float], robot: RobotParams) -> tuple[float, float]:
    """Return per-axis ``weights`` set for Table I's mass, scaled to ``robot``'s (``_table_i_mass_scale``)."""
    scale = _table_i_mass_scale(robot)
    return (float(weights[0]) * scale, float(weights[1]) * scale)


@dataclass(frozen=True)
class CpMpcParams:
    """Parameters of ``cp_mpc`` (scenario ``[controller.params]``); tuples are ``(x axis, y axis)`` of the CP.

    Attributes:
        paper: use the paper's exact formulation (see the module docstring); overrides ``first_step``,
            ``terminal``, ``push_model``, ``resolve_on_push`` and drops the flywheel states.
        oracle: read the true push instead of estimating it (comparison only).
        rate_hz: how often ``step`` wants to be called, in [Hz].
        resolve_period: time between QP solves, in [s].
        step: nominal step ``T``, in [s]; ``N = round(horizon / step)``.
        horizon: prediction horizon, in [s].
        first_step: first step of the geometrically growing steps, in [s] (``= step`` for uniform steps).
            The torque is a state that the plan ramps to its first knot, so this is the hip strategy's
            reaction time: 0.005 s (0.01 until the thirteenth session) lifts every ``lipm`` direction by
            1-1.5 % (rock 90 deg 460 -> 464 N, floor 0 deg 1288 -> 1307 N); 0.002 s adds little more.
        support_margin: safety inset of the support footprint the plan keeps the CoP in, in [m]
            (``SupportPolygon.inset``: 1 cm inside a sole's edges).
        support_margin_fraction: the inset takes at most this fraction of an edge's distance from the
            support's centre (default ``DEFAULT_SUPPORT_MARGIN_FRACTION``, 0.4: 1.2 cm of a 2 cm beam are
            used, where the whole-body layer's contact points lie, ``surena_sim.terrains.lumber``).
        support_margin_double: the inset on two feet (both soles loaded at ``reset``), in [m]; ``None``:
            ``support_margin``. With both feet down the CoP at a corner of the polygon is one sole's corner
            carrying the whole load, and with the realistic sensor set the sole pivoted on it: the floor's
            rear diagonals (135 / 225 deg) lost by the stance foot's tilt at 0.71 of the bound. 3 cm keeps
            the CoP off the corner: realistic floor map min / mean 0.708 / 0.830 -> 0.736 / 0.819, ideal
            0.851 / 0.902 -> 0.848 / 0.877 (``docs/sweeps/2026-12-24-point-return``); on one foot it costs
            the beam's 135 deg (0.812 -> 0.782, ``docs/sweeps/2026-12-24-model-mass``). Not the default:
            on the Unitree G1's 17 cm soles 3 cm cost its floor map four directions below 0.7 (min / mean
            0.752 / 0.843 -> 0.650 / 0.778: 0 and 180 deg 0.65); an inset scaled to the soles was not
            measured.
        torque_limit: ``|Hdot|`` bound, the same on both axes, in [N m] (0 disables the hip strategy);
            default: the robot's per-axis limits (``robot.flywheel``, derived from its motors, 190 N m cap).
        flywheel_angle_limit: ``|theta|`` bound, the same on both axes, in [rad] (default formulation only);
            default: the robot's per-axis limits (``robot.flywheel``, from its joint ranges, 1.5 rad cap).
        torque_limit_shape, angle_limit_shape: ``"box"`` (each axis on its own) or ``"disc"`` (the magnitude);
            default: the robot's (torque a box, angle a disc). A disc is split between the two per-axis QPs
            as the capturability bound would for the estimated push on the usable support
            (``surena_sim.stress.bound.best_split``), re-chosen at each solve while a push is sensed and the
            upper body is near upright, held otherwise (diagonal before the first push).
        flywheel_angle_margin: the plan keeps ``|theta| <= flywheel_angle_limit - margin`` at its knots, in
            [rad] (the angle between knots and the push estimate's lag overshoot slightly).
        flywheel_return_room: an angle near or past the plan's bound (a lean beyond what the split gives
            this axis) is bounded at the current angle plus this, in [rad], but never past the lean the
            robot's own limits leave the axis (the whole disc, less the other axis's current share). The
            return from a lean on a point contact starts with a turn further into it; bounded at the
            current angle the plan could not make that turn and put the return at the end of its horizon
            at every re-solve. Default 0.05 rad: it lifted the full-body rock map's min from 0.73 to 0.83
            and kept the beam's and the floor's >= 0.81 (``docs/sweeps/2026-12-24-return-room``);
            ``qp.MIN_ANGLE_ROOM_RAD`` (1 mrad) is the former fixed relaxation.
        flywheel_lean_map: the flywheel angle the plan starts from is the robot's torso lean mapped to the
            equivalent flywheel's angle by the capacity its joint stages have used
            (:class:`surena_sim.flywheel.LeanMap`, ``RobotParams.flywheel_lean``); false, or a robot without
            the map, or ``flywheel_angle_limit`` set: the lean itself. Off by default: it lifted rock 56.25
            deg to 0.82 of the bound but took the rock's 16-direction min from 0.83 to 0.71
            (``docs/sweeps/2026-12-24-lean-map``). ``flywheel_rate_residual`` still compares the lean's own
            rate (unmapped) with ``H / I``.
        model_mass_tolerance: the plan's reduced model (mass, flywheel inertia, the normal force the torque
            moves the CMP by, the push estimate's weight) follows the estimate's model mass
            (``StateEstimate.model_mass_kg``: the estimator's, scaled by ``[estimator] adapt_model`` to the
            weight the ankle F/T sensors measure) whenever the two differ by more than this fraction; the
            flywheel inertia scales with the mass, as the adaptation scales every body. ``None`` (the
            default): the model the controller was built with, throughout. With ``[mismatch] mass_scale =
            1.05`` the built model is 5 % heavy all run while the estimator's adapts within a second: at rock
            90 deg, 350 N the belief held the upper body at its lean for 2 s and the torso was still 0.17 rad
            tilted at the end (lost), 0.005 recovered it; rock 0 deg (``--tolerance 60``) with mass errors
            0.9 / 1.0 / 1.1 goes from 1.06 / 1.14 / 0.89 of the bound to 1.14 at all three. But the realistic
            set's 16-direction maps did not gain (rock min / mean 0.650 / 0.932 -> 0.630 / 0.905, 90 deg
            0.65 -> 0.81, others down; floor 0.708 / 0.831 -> 0.706 / 0.832;
            ``docs/sweeps/2026-12-24-model-mass``), so it is off by default. Without a mismatch the adapted
            mass wanders 0.23 % (``paper-rock``) to 0.43 % (a 1400 N floor push at 135 deg): 0.005 leaves
            such runs bit for bit as with ``None``.
        flywheel_angle_stride: bound the angle at every n-th knot, counted back from the last (fewer QP rows:
            2 halves them; the smooth angle between bounded knots stays within the margin).
        terminal_cop_margin: the plan's last CoP knot (where the ``"capturable"`` terminal puts the CP) keeps
            this far inside the usable support, at most a quarter of its width per axis, in [m] (0: on its
            edge). A CP captured on the edge with the flywheel at its angle limit is stuck: the CoP cannot
            drive it back and returning the flywheel pushes it out; ending the horizon inside costs almost
            nothing now (``exp(-omega T)`` of the margin) and keeps the way back open. Not in paper mode.
        cp_inside_margin: once a push is over (:class:`PushOver`: ``cp_inside_after`` seconds quiet), the plan
            keeps the CP this far inside the usable support at every ``cp_inside_stride``-th knot (soft: one
            slack per axis, the largest excursion, weight ``w_cp_inside``), in [m], on each axis whose usable
            support spans at least ``CP_INSIDE_MIN_SPAN`` (4) margins; ``None``: no such rows. The return of
            the upper body moves the CMP back, and a plan that let the CP out past the CoP's reach to bring
            the torso up sooner, counting on the flywheel to fetch it, left it parked on the edge: the Unitree
            H1 after a 675 N floor push at 67.5 deg stood with the CP 0.077 m out (the CoP at its 0.076 m
            limit, realised 1.6 mm short of the plan's) while the plan, re-solved, put the CP's return at the
            end of its horizon behind the torso's; with the rows its floor map's min / mean went 0.640 / 0.806
            -> 0.680 / 0.835 (``docs/sweeps/2026-12-25-cp-inside``). Not across a beam nor on a point (there
            the CoP cannot drive the CP back, and the rows made the lipm plant's beam hold it with the
            flywheel alone: 1.35 rad of roll for a 100 N push), not in paper mode.
        cp_inside_stride: see ``cp_inside_margin`` (>= 1).
        cp_inside_after: see ``cp_inside_margin``, in [s] (> 0); longer than the run (``--set
            controller.params.cp_inside_after=1e9``) leaves the rows off from a scenario file or the command
            line, where ``None`` cannot be written.
        w_cp_inside: weight of the CP-inside slack, in [1/m] and [1/m^2]. 1e9 (first 1e10): the H1's
            floor map's min 0.680 -> 0.711 (292.5 deg 0.68 -> 0.71), ``surena3``'s floor 0.879 -> 0.884, its
            beam 0.777 -> 0.823, the G1's floor 0.812 either way (``docs/sweeps/2026-12-25-hip-horizon``).
        w_cp: CP error weight ``alpha_1 / alpha_5``, in [1/m^2]; default ``DEFAULT_W_CP`` (1e6), with
            ``paper = true`` Table I's 1.
        w_torque_rate: ``Hddot`` weight ``alpha_2 / alpha_6``, in [1/(N m/s)^2]; unset:
            ``DEFAULT_W_TORQUE_RATE`` (1 sagittal, 0.1 lateral) scaled by the robot's mass (see
            :meth:`torque_rate_weights`), with ``paper = true`` Table I's 3 and 1.
        w_torque_rate_return: the ``Hddot`` weights on a point support (the rock, ``SupportPolygon.kind ==
            "point"`` at ``reset``) once a push has been over for ``return_after`` seconds (the estimate,
            low-passed over 0.1 s, below ``push_resolve_threshold``: :class:`PushOver`), for Table I's
            98 kg and scaled by the robot's mass as the default is; ``None``: no change. On a point the
            flywheel is the only way to move the CMP, and the plan's return of the upper body (a small turn
            further into the lean, then back) asked torques of a few N m: with the realistic sensor set
            and model error the body did not realise them and the torso stood 0.11-0.14 rad over for
            seconds (rock 202.5 deg, 396 N). A hundredth of the default asks for a firmer return; during
            the push and the capture a lower weight jerked the stance foot off its point (a tenth, all run:
            ideal sensors, 337.5 deg, 567 N), so it waits (``docs/sweeps/2026-12-24-point-return``). Not
            used in paper mode.
        return_after: see ``w_torque_rate_return``, in [s] (> 0); longer than the run (``--set
            controller.params.return_after=1e9``) turns the return's weights off from a scenario file or
            the command line, where ``None`` cannot be written.
        w_cop_rate: ``pdot`` weight ``alpha_3 / alpha_7``.
        w_torque: ``Hdot`` weight ``alpha_4 / alpha_8``.
        w_cop: CoP offset from the support centre, in [1/m^2] (not in the paper, 0 in paper mode): with the
            Table I weights the CoP path is almost free (``alpha_3 = 1e-6``), the condensed Hessian nearly
            singular and two solvers return CoP plans centimetres apart; this weight (1e5, the CP's until
            that went to 1e6; much smaller ones leave ProxQP's cold solves needing thousands of iterations)
            makes the plan unique and ProxQP's warm starts fast.
        w_flywheel_angle: flywheel-angle weight, in [1/rad^2] (default formulation only).
        w_flywheel_momentum: flywheel-momentum weight, in [1/(N m s)^2] (default formulation only), for
            Table I's 98 kg (scaled to the robot's mass: :meth:`flywheel_momentum_weights`).
        w_flywheel_momentum_point: the same on a point support (the rock, ``SupportPolygon.kind ==
            "point"`` at ``reset``): there the CoP cannot help to stop the upper body's return, only the
            momentum's cost damps it. The lateral 1000 (rock 112.5 deg 333 -> 413 N when it came) slowed
            the upper body's return so much that the torso was still tilted at the end of the run after
            sideways pushes; since the hip yaws hold their posture (``WholeBodyGains.w_posture_leg_yaw``)
            the lateral 100 lifts the rock's 16-direction map from min / mean 0.691 / 0.937 to 0.752 /
            0.974 (``docs/sweeps/2026-12-23-hip-yaw``). Equal to ``w_flywheel_momentum`` by default; kept
            as its own parameter for studying the return on a point.
        w_flywheel_angle_point: ``w_flywheel_angle`` on a point support. There a torque moves the CMP off
            the one point the CoP has, so returning the upper body costs CP error and the plan, re-solved
            every tick, kept putting the return at the end of its horizon: with the realistic sensor set
            the torso stood 0.11-0.14 rad tilted for 2 s after a 396 N push at 202.5 deg, the commanded
            torque about zero. A heavier weight returns it sooner but costs the ideal map a direction:
            (1e6, 3e5) rock 337.5 deg 0.85 -> 0.72 of the bound, (6e5, 2e5) 202.5 deg 0.81 -> 0.63
            (``docs/sweeps/2026-12-24-rock-return``); so equal to ``w_flywheel_angle`` by default.
        flywheel_rate_residual: the torso's measured tilt rate less the model's ``H / I`` (the momentum
            the other links carry) is predicted to decay over this time constant, in [s], and the angle it
            adds enters the plan (0, the default: the model's ``theta_dot = H / I`` alone; 0.3 s made the
            rock's 16-direction map worse, ``docs/sweeps/2026-12-22-flywheel-return``).
        w_terminal: weight of the terminal-condition slacks.
        w_angle_slack: weight of the flywheel-angle slack.
        terminal: ``"capturable"`` or ``"paper"`` (see ``qp.py``).
        push_model: ``"decay"``, ``"first_step"`` or ``"hold"``.
        push_decay: time constant of the ``"decay"`` push model, in [s].
        push_filter: low-pass time constant of the push estimator, in [s].
        resolve_on_push: re-solve at once when the push estimate changes by more than
            ``push_resolve_threshold`` [N] since the last solve.
        push_resolve_threshold: see ``resolve_on_push``, in [N].
        eps_abs: ProxQP absolute tolerance (scaled problem).
        max_iter: ProxQP iteration limit per solve.

    """

    paper: bool = False
    oracle: bool = False
    rate_hz: float = 1000.0
    resolve_period: float = 0.01
    step: float = 0.05
    horizon: float = 1.5
    first_step: float = 0.005
    support_margin: float = DEFAULT_SUPPORT_MARGIN_M
    support_margin_fraction: float = DEFAULT_SUPPORT_MARGIN_FRACTION
    support_margin_double: float | None = None
    torque_limit: float | None = None
    flywheel_angle_limit: float | None = None
    torque_limit_shape: str | None = None
    angle_limit_shape: str | None = None
    flywheel_angle_margin: float = 0.02
    flywheel_return_room: float = 0.05
    flywheel_lean_map: bool = False
    model_mass_tolerance: float | None = None
    flywheel_angle_stride: int = 2
    terminal_cop_margin: float = 0.02
    cp_inside_margin: float | None = 0.01
    cp_inside_stride: int = 2
    cp_inside_after: float = 0.2
    w_cp_inside: float = 1e9
    w_cp: tuple[float, float] | None = None
    w_torque_rate: tuple[float, float] | None = None
    w_torque_rate_return: tuple[float, float] | None = (0.01, 0.001)
    return_after: float = 1.0
    w_cop_rate: tuple[float, float] = (1e-6, 1e-6)
    w_torque: tuple[float, float] = (1e-3, 1e-3)
    w_cop: tuple[float, float] = (1e5, 1e5)
    w_flywheel_angle: tuple[float, float] = (3e5, 1e5)
    w_flywheel_momentum: tuple[float, float] = (300.0, 100.0)
    w_flywheel_momentum_point: tuple[float, float] = (300.0, 100.0)
    w_flywheel_angle_point: tuple[float, float] = (3e5, 1e5)
    flywheel_rate_residual: float = 0.0
    w_terminal: float = 1e10
    w_angle_slack: float = 1e10
    terminal: str = "capturable"
    push_model: str = "decay"
    push_decay: float = 0.05
    push_filter: float = 0.002
    resolve_on_push: bool = True
    push_resolve_threshold: float = 20.0
    eps_abs: float = 1e-7
    max_iter: int = 30

    def torque_rate_weights(self, robot: RobotParams, returning: bool = False) -> tuple[float, float]:
        """Return the ``Hddot`` weights (x axis, y axis) for ``robot``, in [1/(N m/s)^2].

        ``w_torque_rate`` as given; unset, Table I's in paper mode, else ``DEFAULT_W_TORQUE_RATE`` (set for
        Table I's 98 kg) times ``(98 kg / robot.mass_kg)^2``: a lighter robot's torques are as much smaller,
        and the same weight would let them jerk (the Unitree G1, 33 kg, slipped its foot off the rock in the
        scaled paper push with the unscaled weight). With ``returning`` (on a point support after a push)
        and ``w_torque_rate_return`` set (not in paper mode): that, times the same mass scale.
        """
        if returning and self.w_torque_rate_return is not None and not self.paper:
            return _for_mass(self.w_torque_rate_return, robot)
        if self.w_torque_rate is not None:
            return (float(self.w_torque_rate[0]), float(self.w_torque_rate[1]))
        if self.paper:
            return PAPER_W_TORQUE_RATE
        return _for_mass(DEFAULT_W_TORQUE_RATE, robot)

    def flywheel_momentum_weights(self, robot: RobotParams, point: bool = False) -> tuple[float, float]:
        """Return the flywheel-momentum weights (x axis, y axis) for ``robot``, in [1/(N m s)^2].

        ``w_flywheel_momentum`` (``w_flywheel_momentum_point`` on a point support) times ``(98 kg /
        robot.mass_kg)^2``, as :meth:`torque_rate_weights`: a lighter robot's momenta are as much smaller and
        the same weight would leave its upper body's return undamped (the Unitree G1, 33 kg, swung its torso
        0.1-0.4 rad with a 2 s period on the rock for seconds after the scaled paper push).
        """
        w = self.w_flywheel_momentum_point if point else self.w_flywheel_momentum
        return _for_mass(w, robot)

    def flywheel_angle_weights(self, point: bool = False) -> tuple[float, float]:
        """Return the flywheel-angle weights (x axis, y axis), in [1/rad^2].

        ``w_flywheel_angle``, or ``w_flywheel_angle_point`` on a point support (not scaled by the mass).
        """
        w = self.w_flywheel_angle_point if point else self.w_flywheel_angle
        return (float(w[0]), float(w[1]))

    def __post_init__(self) -> None:
        # unset weights: Table I's in paper mode, this package's otherwise (frozen: set through object)
        if self.w_cp is None:
            object.__setattr__(self, "w_cp", PAPER_W_CP if self.paper else DEFAULT_W_CP)
        positive = ("rate_hz", "resolve_period", "step", "horizon", "first_step")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.flywheel_angle_limit is not None and not self.flywheel_angle_limit > 0:
            raise ValueError(f"flywheel_angle_limit must be > 0, got {self.flywheel_angle_limit}")
        check_inset(self.support_margin, self.support_margin_fraction)
        if self.support_margin_double is not None:
            check_inset(self.support_margin_double, self.support_margin_fraction, "support_margin_double")
        if self.torque_limit is not None and self.torque_limit < 0:
            raise ValueError(f"torque_limit must be >= 0, got {self.torque_limit}")
        for name in ("torque_limit_shape", "angle_limit_shape"):
            if getattr(self, name) not in (None, *SHAPES):
                raise ValueError(f"{name} must be one of {', '.join(SHAPES)}, got {getattr(self, name)!r}")
        if not 0 <= self.flywheel_angle_margin < (self.flywheel_angle_limit or math.inf):
            raise ValueError(
                "flywheel_angle_margin must be in [0, flywheel_angle_limit), "
                f"got {self.flywheel_angle_margin}"
            )
        if self.horizon < self.step:
            raise ValueError(f"horizon ({self.horizon}) must be >= step ({self.step})")
        n = round(self.horizon / self.step)
        if self.first_step > self.horizon / n * (1 + 1e-9):
            raise ValueError(
                f"first_step must be <= horizon / N = {self.horizon / n:.4g} s, got {self.first_step}"
            )
        for name in (
            "w_cp",
            "w_cop_rate",
            "w_torque",
            "w_cop",
            "w_flywheel_angle",
            "w_flywheel_momentum",
            "w_flywheel_momentum_point",
            "w_flywheel_angle_point",
        ):
            if min(getattr(self, name)) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if self.w_torque_rate_return is not None and min(self.w_torque_rate_return) <= 0:
            raise ValueError(f"w_torque_rate_return must be > 0, got {self.w_torque_rate_return}")
        if not self.return_after > 0:
            raise ValueError(f"return_after must be > 0, got {self.return_after}")
        if (self.w_torque_rate is not None and min(self.w_torque_rate) <= 0) or min(self.w_cop_rate) <= 0:
            raise ValueError("w_torque_rate and w_cop_rate must be > 0 (they keep the QP strictly convex)")
        if self.w_terminal <= 0 or self.w_angle_slack <= 0:
            raise ValueError("w_terminal and w_angle_slack must be > 0")
        if self.terminal not in TERMINALS:
            raise ValueError(f"terminal must be one of {', '.join(TERMINALS)}, got {self.terminal!r}")
        if self.push_model not in PUSH_MODELS:
            raise ValueError(f"push_model must be one of {', '.join(PUSH_MODELS)}, got {self.push_model!r}")
        if self.push_decay <= 0 or self.push_filter < 0 or self.push_resolve_threshold <= 0:
            raise ValueError("push_decay and push_resolve_threshold must be > 0, push_filter >= 0")
        if self.flywheel_rate_residual < 0:
            raise ValueError(f"flywheel_rate_residual must be >= 0, got {self.flywheel_rate_residual}")
        if self.terminal_cop_margin < 0:
            raise ValueError(f"terminal_cop_margin must be >= 0, got {self.terminal_cop_margin}")
        if not self.flywheel_return_room > 0:
            raise ValueError(f"flywheel_return_room must be > 0, got {self.flywheel_return_room}")
        if self.model_mass_tolerance is not None and not self.model_mass_tolerance >= 0:
            raise ValueError(f"model_mass_tolerance must be >= 0, got {self.model_mass_tolerance}")
        if self.flywheel_angle_stride < 1:
            raise ValueError(f"flywheel_angle_stride must be >= 1, got {self.flywheel_angle_stride}")
        if self.cp_inside_margin is not None and not self.cp_inside_margin >= 0:
            raise ValueError(f"cp_inside_margin must be >= 0, got {self.cp_inside_margin}")
        if self.cp_inside_stride < 1 or not self.w_cp_inside > 0 or not self.cp_inside_after > 0:
            raise ValueError("cp_inside_stride must be >= 1, w_cp_inside and cp_inside_after > 0")
        if self.eps_abs <= 0 or self.max_iter < 1:
            raise ValueError("eps_abs must be > 0 and max_iter >= 1")

    @property
    def n_steps(self) -> int:
        """Horizon length in steps."""
        return round(self.horizon / self.step)

    def flywheel_limits(self, robot: RobotParams) -> FlywheelLimits:
        """Return the robot's flywheel limits with this controller's overrides applied."""
        lim = robot.flywheel
        if self.torque_limit is not None:
            lim = replace(lim, torque_Nm=(self.torque_limit, self.torque_limit))
        if self.flywheel_angle_limit is not None:
            lim = replace(
                lim, angle_rad=(self.flywheel_angle_limit, self.flywheel_angle_limit), angle_negative_rad=None
            )
        if self.torque_limit_shape is not None:
            lim = replace(lim, torque_shape=self.torque_limit_shape)
        if self.angle_limit_shape is not None:
            lim = replace(lim, angle_shape=self.angle_limit_shape)
        return lim

    def steps_s(self) -> np.ndarray:
        """Step lengths of the horizon, shape ``(N,)`` in [s]."""
        first = self.step if self.paper else self.first_step
        return horizon_steps(self.horizon, self.n_steps, min(first, self.horizon / self.n_steps))


@dataclass
class _AxisSolver:
    """Everything of one axis: model, condensed QP, workspace, the last plan."""

    index: int
    model: AxisModel
    prediction: Prediction
    qp: AxisQp
    workspace: ProxQpWorkspace
    plan: AxisPlan | None = None
    knots_p: np.ndarray | None = None
    knots_tau: np.ndarray | None = None
    last_data: QpData | None = None


class CpMpcController(BalanceController):
    """The capture-point MPC. See the module docstring.

    Args:
        params: ``[controller.params]`` (validated against :class:`CpMpcParams`).
        robot: the robot's reduced-model parameters (mass, CoM height, flywheel inertia).

    """

    Params = CpMpcParams

    def __init__(self, params: Mapping[str, Any] | None, robot: RobotParams) -> None:
        super().__init__(params, robot)
        p: CpMpcParams = self.params
        self.rate_hz = p.rate_hz
        self.wants_oracle = p.oracle
        self.with_flywheel = not p.paper
        self.terminal = "paper" if p.paper else p.terminal
        self.push_model = "first_step" if p.paper else p.push_model
        self.resolve_on_push = p.resolve_on_push and not p.paper
        self.steps_s = p.steps_s()
        self.knot_times_s = np.concatenate([[0.0], np.cumsum(self.steps_s)])
        tr = p.flywheel_rate_residual
        # angle per unit of residual rate at the end of each step, in [s]: int_0^t exp(-s / tr) ds
        self._residual_gain_s = tr * -np.expm1(-self.knot_times_s[1:] / tr) if tr > 0 else None
        #: the reduced model the controller was built with (``self.robot``: the one it plans with now)
        self.built_robot = robot
        self._point_support = False
        self._returning = False
        #: whether the QPs carry the CP-inside rows (``cp_inside_margin``; never in paper mode)
        self._cp_inside_rows = p.cp_inside_margin is not None and not p.paper
        self._push_quiet = False
        self.n_model_updates = 0
        self.normal_force_N = robot.weight_N
        self.estimator = PushEstimator(robot.mass_kg, robot.gravity_mps2, p.push_filter)
        self.limits = p.flywheel_limits(robot)
        use_map = p.flywheel_lean_map and p.flywheel_angle_limit is None
        self._lean_map = robot.flywheel_lean if use_map else None
        self.usable_support = SupportInset(p.support_margin, p.support_margin_fraction)
        self._split_shapes = "disc" in (self.limits.torque_shape, self.limits.angle_shape)
        self._split_cache: dict[tuple[int, bytes], float] = {}
        self.push_event = PushEvent(p.push_resolve_threshold)
        self.push_over = PushOver(p.push_resolve_threshold, p.return_after)
        self.push_quiet = PushOver(p.push_resolve_threshold, p.cp_inside_after)
        self._axis_torque, self._axis_angle = self._axis_limits(None)
        self.axes: list[_AxisSolver] = self._make_axes(point=False)
        self.record_qps = False
        self.recorded_qps: list[tuple[int, QpData]] = []
        self._reset_counters()

    def _make_axes(self, point: bool, returning: bool = False) -> list[_AxisSolver]:
        """Build both axes' models, QPs and workspaces (a point support's weights with ``point``).

        ``returning``: on a point, the return's torque-rate weights (``w_torque_rate_return``).
        """
        p: CpMpcParams = self.params
        robot = self.robot
        axes: list[_AxisSolver] = []
        torque_rate = p.torque_rate_weights(robot, returning=point and returning)
        momentum_weights = p.flywheel_momentum_weights(robot, point=point)
        angle_weights = p.flywheel_angle_weights(point=point)
        # inertia about y turns the sagittal (x) CP, about x the lateral (y) CP
        inertia = (robot.flywheel_inertia_kgm2[1], robot.flywheel_inertia_kgm2[0])
        for i in range(2):
            model = AxisModel(
                omega_radps=robot.omega_radps,
                mass_kg=robot.mass_kg,
                gravity_mps2=robot.gravity_mps2,
                inertia_kgm2=float(inertia[i]),
                with_flywheel=self.with_flywheel,
                push_model=self.push_model,
                push_decay_s=p.push_decay,
            )
            prediction = build_prediction(model, self.steps_s)
            weights = AxisWeights(
                cp=p.w_cp[i],
                torque_rate=torque_rate[i],
                cop_rate=p.w_cop_rate[i],
                torque=p.w_torque[i],
                flywheel_angle=angle_weights[i],
                flywheel_momentum=momentum_weights[i],
                cop=0.0 if p.paper else p.w_cop[i],
                terminal=p.w_terminal,
                angle_slack=p.w_angle_slack,
                cp_inside_slack=p.w_cp_inside,
            )
            limits = AxisLimits(
                torque_Nm=self._axis_torque[i],
                angle_rad=max(max(self._axis_angle[i]) - p.flywheel_angle_margin, 1e-3),
            )
            qp = AxisQp(
                prediction,
                weights,
                limits,
                self.terminal,
                reference_step_s=p.step,
                angle_stride=p.flywheel_angle_stride,
                return_room_rad=p.flywheel_return_room,
                cp_inside_stride=p.cp_inside_stride if self._cp_inside_rows_on(point) else 0,
            )
            workspace = ProxQpWorkspace(qp.n_z, qp.n_eq, qp.n_in, eps_abs=p.eps_abs, max_iter=p.max_iter)
            axes.append(_AxisSolver(i, model, prediction, qp, workspace))
        return axes

    def _cp_inside_rows_on(self, point: bool) -> bool:
        """Whether the QPs carry the CP-inside rows on this support kind (never on a point)."""
        return self._cp_inside_rows and not point

    def _use_robot(self, robot: RobotParams) -> None:
        """Plan with the reduced model ``robot`` from now on (the plans so far kept; warm starts lost)."""
        self.robot = robot
        self.normal_force_N = robot.weight_N
        self.estimator.set_mass(robot.mass_kg)
        self._split_cache.clear()
        self._rebuild_axes()

    def _follow_return(self, t: float, force: np.ndarray) -> None:
        """On a point support: the return's torque-rate weights once a push is ``return_after`` over."""
        returning = self.push_over.update(t, force)
        if returning != self._returning:
            self._returning = returning
            self._rebuild_axes()

    def _rebuild_axes(self) -> None:
        """Rebuild the axes for the current model and weights, keeping their plans (warm starts lost)."""
        old = self.axes
        self.axes = self._make_axes(point=self._point_support, returning=self._returning)
        for new, ax in zip(self.axes, old, strict=True):
            new.plan, new.knots_p, new.knots_tau = ax.plan, ax.knots_p, ax.knots_tau

    def _follow_model_mass(self, estimate: StateEstimate) -> None:
        """Rebuild the plan's model for the estimate's model mass if it moved (``model_mass_tolerance``)."""
        tolerance = self.params.model_mass_tolerance
        mass = estimate.model_mass_kg
        if tolerance is None or mass is None or not mass > 0:
            return
        current = self.robot.mass_kg
        if abs(mass - current) <= tolerance * current:
            return
        scale = float(mass) / current
        self._use_robot(
            replace(
                self.robot,
                mass_kg=float(mass),
                flywheel_inertia_kgm2=tuple(float(x) * scale for x in self.robot.flywheel_inertia_kgm2),
            )
        )
        self.n_model_updates += 1
        _LOG.debug("cp_mpc: plans with the model mass %.2f kg from t = %.3f s", mass, estimate.time_s)

    def _axis_limits(
        self, direction: np.ndarray | None, support: SupportPolygon | None = None
    ) -> tuple[tuple[float, float], tuple[tuple[float, float], tuple[float, float]]]:
        """Per CP axis ``(x, y)``: torque and angle limits, the disc-shaped ones split for ``direction``.

        The x CP is moved by the torque about y and the pitch, the y CP by the torque about x and the roll.
        Each axis's angle limit is ``(below, above)``: the magnitudes its angle state may reach under and
        over zero (the x axis's state is the pitch, the y axis's minus the roll), from the two signs' limits.
        """
        phi = 0.25 * math.pi  # before any push: the diagonal
        if direction is not None and support is not None:
            phi = self._best_split(direction, support)
        (tau_x, tau_y), (positive, negative) = self.limits.split_signed(phi)
        return (tau_y, tau_x), ((negative[1], positive[1]), (positive[0], negative[0]))

    def _best_split(self, direction: np.ndarray, support: SupportPolygon) -> float:
        """Return the bound's best split for a push along ``direction`` (cached per 1 deg and shape)."""
        angle = round(math.degrees(math.atan2(float(direction[1]), float(direction[0])))) % 360
        rel = support.vertices_in_world - support.center_in_world
        key = (angle, np.round(rel, 3).tobytes())
        phi = self._split_cache.get(key)
        if phi is None:
            u = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
            phi, _ = best_split(self.limits, rel, u, self.robot, min_split_rad=MIN_SPLIT_RAD)
            if len(self._split_cache) > 4096:
                self._split_cache.clear()
            self._split_cache[key] = phi
        return phi

    def _reset_counters(self) -> None:
        self._t_solve = -np.inf
        self._force_at_solve = np.zeros(3)
        self._cop = np.zeros(2)
        self._torque_axis = np.zeros(2)
        self.n_solves = 0
        self.n_cold_fallbacks = 0
        self.n_failures = 0
        self.n_slack_used = 0
        self.last_diagnostics: dict[str, float] = {}

    def reset(self, estimate: StateEstimate) -> None:
        """Start a run: the CoP state at the measured CoP (inside the polygon), no torque, no plan."""
        self._reset_counters()
        self._axis_torque, self._axis_angle = self._axis_limits(None)
        p: CpMpcParams = self.params
        self._point_support = estimate.support.kind == "point"
        self._returning = False
        self._push_quiet = False
        feet = sum(bool(w.in_contact) for w in estimate.foot_wrenches.values())
        double = p.support_margin if p.support_margin_double is None else p.support_margin_double
        self.usable_support.set_margin(double if feet >= 2 else p.support_margin)
        if self.robot is not self.built_robot:  # a model mass followed in the last run
            self._use_robot(self.built_robot)
        momentum = p.flywheel_momentum_weights(self.robot, point=self._point_support)
        angle = p.flywheel_angle_weights(point=self._point_support)
        torque_rate = p.torque_rate_weights(self.robot)
        if (
            momentum != tuple(ax.qp.weights.flywheel_momentum for ax in self.axes)
            or angle != tuple(ax.qp.weights.flywheel_angle for ax in self.axes)
            or torque_rate != tuple(ax.qp.weights.torque_rate for ax in self.axes)
            or any(ax.qp.cp_inside != self._cp_inside_rows_on(self._point_support) for ax in self.axes)
        ):
            self.axes = self._make_axes(point=self._point_support)
        self.push_event.reset()
        self.push_over.reset()
        self.push_quiet.reset()
        self.estimator.reset(estimate)
        self._cop = self.usable_support(estimate.support).closest_point(np.asarray(estimate.cop_in_world)[:2])
        for ax in self.axes:
            ax.plan = None
            ax.knots_p = ax.knots_tau = None

    # --- one tick -------------------------------------------------------------------------------------

    def step(self, estimate: StateEstimate) -> BalanceCommand:
        """Return the command for this tick, re-solving the MPC when due."""
        p: CpMpcParams = self.params
        t = float(estimate.time_s)
        if p.oracle:
            true_push = estimate.push_force_true_in_world
            force = np.zeros(3) if true_push is None else np.asarray(true_push, dtype=float)
        else:
            force = self.estimator.update(estimate)
        self.push_event.update(t, force)
        if self._point_support and p.w_torque_rate_return is not None and not p.paper:
            self._follow_return(t, force)
        elif self.axes[0].qp.cp_inside:
            self._push_quiet = self.push_quiet.update(t, force)
        due = t - self._t_solve >= p.resolve_period - 1e-9
        if not due and self.resolve_on_push:
            due = bool(np.max(np.abs(force[:2] - self._force_at_solve[:2])) > p.push_resolve_threshold)
        diagnostics: dict[str, float] = {}
        if due:
            self._follow_model_mass(estimate)
            diagnostics = self._solve(estimate, force, t)
        # the command is held for one call period: use the plan's value at its midpoint (its average)
        cop, torque_axis = self._follow_plan(t - self._t_solve + 0.5 / self.rate_hz)
        self._cop, self._torque_axis = cop, torque_axis
        flywheel_torque = np.array([-torque_axis[1], torque_axis[0]])  # [Hdot_x, Hdot_y]
        cmp = cop + torque_axis / self.normal_force_N
        diagnostics["push_estimate_x_N"] = float(force[0])
        diagnostics["push_estimate_y_N"] = float(force[1])
        return BalanceCommand(cop, flywheel_torque, cmp, diagnostics)

    def _axis_state(self, estimate: StateEstimate, i: int, force: np.ndarray) -> np.ndarray:
        """``x0`` of axis ``i`` from the estimate, the commanded CoP and torque (clipped to the limits)."""
        omega = self.robot.omega_radps
        c = float(estimate.com_in_world[i])
        xi = c + float(estimate.com_velocity_in_world[i]) / omega
        lo, hi = self.usable_support(estimate.support).bounds()
        cop = float(np.clip(self._cop[i], lo[i], hi[i]))
        lim = self._axis_torque[i]
        tau = float(np.clip(self._torque_axis[i], -lim, lim))
        x0 = [c, xi, cop, tau, float(force[i])]
        if self.with_flywheel:
            momentum = np.asarray(estimate.angular_momentum_about_com_in_world)
            tilt = self._lean(estimate)
            if i == 0:
                x0 += [float(momentum[1]), float(tilt[1])]
            else:
                x0 += [-float(momentum[0]), -float(tilt[0])]
        return np.array(x0)

    def _lean(self, estimate: StateEstimate) -> np.ndarray:
        """Return the flywheel angle ``[roll, pitch]`` of the estimate's torso lean, in [rad]."""
        tilt = np.asarray(estimate.torso_tilt_in_world, dtype=float)[:2]
        return tilt if self._lean_map is None else self._lean_map.equivalent(tilt)

    def _theta_offset(self, estimate: StateEstimate, ax: _AxisSolver, x0: np.ndarray) -> np.ndarray | None:
        """Per-knot angle the residual tilt rate adds (``flywheel_rate_residual``), shape ``(N,)``, [rad]."""
        rate = estimate.torso_tilt_rate_in_world
        if self._residual_gain_s is None or not self.with_flywheel or rate is None:
            return None
        axis_rate = float(rate[1]) if ax.index == 0 else -float(rate[0])  # as the axis state's theta
        residual = axis_rate - float(x0[H_STATE]) / ax.model.inertia_kgm2
        return residual * self._residual_gain_s

    def _room_caps(self, estimate: StateEstimate, margin: float) -> tuple[tuple[float, float], ...] | None:
        """Per CP axis ``(below, above)``: the lean the robot's limits leave it (``flywheel_return_room``).

        In the axis states' signs (the x axis's is the pitch, the y axis's minus the roll), the margin off.
        """
        if not self.with_flywheel:
            return None
        tilt = self._lean(estimate)
        positive, negative = self.limits.angle_left_rad(tilt)
        x_axis = (negative[1] - margin, positive[1] - margin)
        y_axis = (positive[0] - margin, negative[0] - margin)
        return x_axis, y_axis

    def _solve(self, estimate: StateEstimate, force: np.ndarray, t: float) -> dict[str, float]:
        support = self.usable_support(estimate.support)
        lo, hi = support.bounds()
        ref = support.center_in_world
        if self._split_shapes:
            self._update_split(estimate, support)
        margin = self.params.flywheel_angle_margin
        inward = np.minimum(0.0 if self.params.paper else self.params.terminal_cop_margin, 0.25 * (hi - lo))
        cp_margin = self.params.cp_inside_margin
        # the CP-inside rows of an axis whose usable support spans at least 4 margins (not across a beam)
        cp_rows = self._push_quiet and cp_margin is not None
        total_us, iters, slack, angle_slack, cp_slack, status = 0.0, 0, 0.0, 0.0, 0.0, 0
        caps = self._room_caps(estimate, margin)
        for ax in self.axes:
            i = ax.index
            x0 = self._axis_state(estimate, i, force)
            data = ax.qp.build(
                x0,
                float(ref[i]),
                (float(lo[i]), float(hi[i])),
                torque_Nm=self._axis_torque[i],
                angle_rad=(
                    max(self._axis_angle[i][0] - margin, 1e-3),
                    max(self._axis_angle[i][1] - margin, 1e-3),
                ),
                terminal_cop_bounds=(float(lo[i] + inward[i]), float(hi[i] - inward[i])),
                theta_offset=self._theta_offset(estimate, ax, x0),
                room_cap_rad=None if caps is None else caps[i],
                cp_inside_bounds=(
                    (float(lo[i] + cp_margin), float(hi[i] - cp_margin))
                    if cp_rows and hi[i] - lo[i] >= CP_INSIDE_MIN_SPAN * cp_margin
                    else None
                ),
            )
            if self.record_qps:
                self.recorded_qps.append((i, data))
            result = ax.workspace.solve(data)
            total_us += result.solve_us
            iters = max(iters, result.iterations)
            if result.fallback == "cold":
                self.n_cold_fallbacks += 1
                status = max(status, 1)
            if not result.ok:
                self.n_failures += 1
                status = 2
                _LOG.warning(
                    "cp_mpc: axis %s QP failed (%s) at t = %.3f s; following the last plan",
                    AXES[i],
                    result.status,
                    t,
                )
                if ax.plan is None:
                    ax.knots_p = np.full(len(self.knot_times_s), x0[2])
                    ax.knots_tau = np.zeros(len(self.knot_times_s))
                else:  # shift the last plan to the current time
                    ax.knots_p, ax.knots_tau = self._shifted_knots(ax, t - self._t_solve)
                continue
            plan = ax.qp.unscale(result.z, x0)
            ax.plan = plan
            ax.knots_p = np.concatenate([[x0[2]], plan.states[:, 2]])
            ax.knots_tau = np.concatenate([[x0[3]], plan.states[:, 3]])
            slack = max(slack, float(np.max(np.abs(plan.terminal_slack))))
            angle_slack = max(angle_slack, plan.angle_slack_rad)
            cp_slack = max(cp_slack, plan.cp_inside_slack_m)
        self._t_solve = t
        self._force_at_solve = force.copy()
        self.n_solves += 1
        # the terminal conditions are soft (weight w_terminal): residuals below SLACK_REPORT_THRESHOLD (1 mm,
        # 1 mrad, 1e-3 tau_max) are the penalty's trade-off, not a plan that gave up
        slack_used = slack > SLACK_REPORT_THRESHOLD or angle_slack > SLACK_REPORT_THRESHOLD
        self.n_slack_used += int(slack_used)
        diag = {
            "solve_us": total_us,
            "iterations": float(iters),
            "slack": slack,
            "angle_slack_rad": angle_slack,
            "cp_inside_slack_m": cp_slack,
            "slack_used": float(slack_used),
            "status": float(status),
            "cold_fallbacks": float(self.n_cold_fallbacks),
            "failures": float(self.n_failures),
        }
        self.last_diagnostics = diag
        return dict(diag)

    def _update_split(self, estimate: StateEstimate, support: SupportPolygon) -> None:
        """Re-split the disc-shaped limits for the push it senses, while one is sensed.

        The split is the capturability bound's best one for a push along the impulse of the push event
        (:class:`PushEvent`) on the usable support, chosen while the push estimate's horizontal magnitude
        exceeds ``push_resolve_threshold`` and the upper body is tilted by less than
        ``SPLIT_HOLD_ANGLE_RATIO`` of its limit; otherwise the last split is held (through the recovery: a
        split that followed the CP error or a decaying estimate would wander from axis to axis and take the
        budget from an axis already using it).
        """
        if not self.push_event.loud:
            return
        tilt = self._lean(estimate)
        if self.limits.angle_ratio(tilt) > SPLIT_HOLD_ANGLE_RATIO:
            return
        self._axis_torque, self._axis_angle = self._axis_limits(self.push_event.impulse_Ns, support)

    def _shifted_knots(self, ax: _AxisSolver, dt: float) -> tuple[np.ndarray, np.ndarray]:
        times = self.knot_times_s + dt
        p = np.interp(times, self.knot_times_s, ax.knots_p)
        tau = np.interp(times, self.knot_times_s, ax.knots_tau)
        return p, tau

    def _follow_plan(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """CoP and per-axis torque of the current plans ``dt`` seconds after their solve."""
        cop, tau = np.zeros(2), np.zeros(2)
        for ax in self.axes:
            if ax.knots_p is None:
                cop[ax.index], tau[ax.index] = self._cop[ax.index], 0.0
                continue
            cop[ax.index] = np.interp(dt, self.knot_times_s, ax.knots_p)
            tau[ax.index] = np.interp(dt, self.knot_times_s, ax.knots_tau)
        return cop, tau
