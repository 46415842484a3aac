"""The condensed per-axis QP of the capture-point MPC: typed data, building, scaling, solving (ProxQP).

Decision variables (SI, before scaling): ``z = [w, s, sigma, sigma_cp]`` with the knots ``w = [w_1 ..
w_N]``, ``w_k = [p_k, tau_k]`` the planned CoP and torque at the end of step ``k - 1`` (the inputs follow as
``u_k = [pdot_k, taudot_k] = (w_{k+1} - w_k) / T_k``), ``s`` one slack per terminal condition,
``sigma >= 0`` one slack on the flywheel-angle bound (only with the flywheel states) and ``sigma_cp >= 0`` one
on the CP-inside rows (only where built, ``cp_inside_stride``). The problem::

    min   sum_k rho_k [ a_cp (xi_{k+1} - xi_ref)^2 + a_p (p_{k+1} - xi_ref)^2 + a_tau tau_{k+1}^2
                        + a_theta theta_{k+1}^2 + a_H H_{k+1}^2
                        + a_pdot pdot_k^2 + a_taudot taudot_k^2 ]  +  w_term |s|^2  +  w_sig (sigma + sigma^2)
                        + w_cp (sigma_cp + sigma_cp^2)
    s.t.  E x_N + s = t(xi_ref)                               terminal conditions, softened by s
          lo <= p_k <= hi,  |tau_k| <= tau_max                 k = 1..N (hard: always feasible)
          |theta_k| <= theta_max + sigma,  sigma >= 0           k = 1..N (flywheel states only)
          lo_cp - sigma_cp <= xi_k <= hi_cp + sigma_cp          every stride-th k (when bounded for the solve)

with ``rho_k = T_k / T_ref`` (the paper's sum over uniform steps, generalised to non-uniform ones). The
slacks make the QP feasible for any state; with large weights they are zero whenever the hard version is
feasible, and the slack used is reported. Terminal conditions (:data:`TERMINALS`): ``"paper"`` is eq. 15
(``xi_N = c_N = p_N = xi_ref``, ``tau_N = 0``); ``"capturable"`` asks only that the plan ends at rest
(``xi_N = p_N``, ``tau_N = 0``, ``H_N = 0``: the CP on the CoP inside the polygon, the flywheel stopped),
leaving the CP's return to the reference to the cost: the CoM and CoP terminal equalities of the paper cost
recoverable push (NOTES erratum 8).

Scaling (NOTES numerics: the Table I weights span 1e-6..3 on quantities of very different size, cond ~1e9):
variables are scaled so that the Hessian has a unit diagonal (``z = D z_scaled``), constraint rows are
normalised to unit norm, then the scaled problem goes to the solver.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from surena_controllers.cp_mpc.model import N_INPUTS, TAU, THETA, XI, C, H, P, Prediction

from surena_sim.proxsuite_build import proxqp

TERMINALS = ("paper", "capturable")
INF = 1e20
MIN_ANGLE_ROOM_RAD = 1e-3
"""An angle at or past its bound is always allowed this much further, in [rad] (the return room's floor)."""
SLACK_UNIT = 1e-3  # scaled slack variables are in [mm] / [mrad] / [mN m]


@dataclass(frozen=True)
class AxisWeights:
    """Cost weights of one axis (SI; see the module docstring).

    Attributes:
        cp: CP error ``a_cp``, in [1/m^2].
        torque_rate: flywheel-torque rate ``a_taudot``, in [1/(N m/s)^2].
        cop_rate: CoP rate ``a_pdot``, in [1/(m/s)^2].
        torque: flywheel torque ``a_tau``, in [1/(N m)^2].
        flywheel_angle: flywheel angle ``a_theta``, in [1/rad^2].
        flywheel_momentum: flywheel momentum ``a_H``, in [1/(N m s)^2].
        cop: CoP offset from the reference ``a_p`` (``(p_{k+1} - xi_ref)^2``), in [1/m^2]: a small weight
            makes the CoP path unique where the Table I cost leaves it (almost) free.
        terminal: terminal-condition slack ``w_term`` (per unit of the condition squared).
        angle_slack: flywheel-angle slack ``w_sig``, in [1/rad] and [1/rad^2].
        cp_inside_slack: slack of the CP-inside rows (:class:`AxisQp` ``cp_inside_stride``), in [1/m] and
            [1/m^2].

    """

    cp: float = 1.0
    torque_rate: float = 3.0
    cop_rate: float = 1e-6
    torque: float = 1e-3
    flywheel_angle: float = 0.0
    flywheel_momentum: float = 0.0
    cop: float = 0.0
    terminal: float = 1e9
    angle_slack: float = 1e9
    cp_inside_slack: float = 1e9


@dataclass(frozen=True)
class AxisLimits:
    """Hard limits of one axis.

    Attributes:
        torque_Nm: ``|tau| <= torque_Nm``, in [N m].
        angle_rad: ``|theta| <= angle_rad``, in [rad] (used with the flywheel states only).

    """

    torque_Nm: float = 190.0
    angle_rad: float = 1.5


@dataclass(frozen=True)
class QpData:
    """A QP in ProxQP's dense form: ``min 1/2 z' H z + g' z`` s.t. equalities, inequalities and bounds.

    The constraints are ``A z = b``, ``l <= C z <= u`` and ``l_box <= z <= u_box``.

    Attributes:
        H: Hessian, shape ``(n, n)``, symmetric positive definite.
        g: gradient, shape ``(n,)``.
        A: equality matrix, shape ``(n_eq, n)``.
        b: equality right-hand side, shape ``(n_eq,)``.
        C: inequality matrix, shape ``(n_in, n)``.
        l: inequality lower bounds, shape ``(n_in,)`` (``-1e20`` for none).
        u: inequality upper bounds, shape ``(n_in,)`` (``1e20`` for none).
        l_box: variable lower bounds, shape ``(n,)`` (``-1e20`` for none).
        u_box: variable upper bounds, shape ``(n,)`` (``1e20`` for none).

    """

    H: np.ndarray
    g: np.ndarray
    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    l: np.ndarray  # noqa: E741 - ProxQP's name
    u: np.ndarray
    l_box: np.ndarray
    u_box: np.ndarray

    def __post_init__(self) -> None:
        n = self.H.shape[0]
        if self.H.shape != (n, n) or self.g.shape != (n,):
            raise ValueError(f"QpData: H {self.H.shape} and g {self.g.shape} do not agree")
        if (
            self.A.shape != (len(self.b), n)
            or self.C.shape != (len(self.l), n)
            or self.u.shape != self.l.shape
        ):
            raise ValueError("QpData: constraint shapes do not agree")
        if self.l_box.shape != (n,) or self.u_box.shape != (n,):
            raise ValueError("QpData: box bounds must have shape (n,)")

    @property
    def n(self) -> int:
        """Number of variables."""
        return self.H.shape[0]


@dataclass(frozen=True)
class AxisPlan:
    """An unscaled solution of one axis' QP.

    Attributes:
        inputs: ``[pdot_k, taudot_k]``, shape ``(N, 2)`` in [m/s] and [N m/s].
        states: predicted ``x_1 .. x_N``, shape ``(N, n)`` (SI).
        terminal_slack: terminal-condition slack, shape ``(n_term,)`` (units of each condition).
        angle_slack_rad: flywheel-angle slack ``sigma``, in [rad] (0 without flywheel states).
        cp_inside_slack_m: CP-inside slack, in [m] (0 without those rows or with them off).

    """

    inputs: np.ndarray
    states: np.ndarray
    terminal_slack: np.ndarray
    angle_slack_rad: float
    cp_inside_slack_m: float = 0.0


class AxisQp:
    """Builds the scaled QP of one axis for any initial state.

    The parts that do not depend on the state are computed once, at construction.

    Args:
        prediction: condensed model over the horizon.
        weights: cost weights.
        limits: torque and flywheel-angle limits.
        terminal: one of :data:`TERMINALS`.
        reference_step_s: ``T_ref`` of the per-step weights ``rho_k = T_k / T_ref``, in [s].
        angle_stride: bound the flywheel angle at every ``angle_stride``-th knot only (fewer rows).
        return_room_rad: an angle near or past its bound is bounded at ``|theta_0|`` plus this, within
            the physical lean :meth:`build` is given, in [rad].
        cp_inside_stride: with ``n > 0``, rows that keep the CP inside the bounds :meth:`build` is given
            (``cp_inside_bounds``) at every ``n``-th knot counted back from the last, softened by one slack
            ``sigma_cp >= 0`` (the largest excursion, weight ``weights.cp_inside_slack``); 0: no rows.
        objective_scale: factor on the scaled objective (after the unit-diagonal scaling); smaller values
            keep the multipliers of nearly active constraints small, which ProxQP's augmented Lagrangian
            needs near the edge of capturability (1e-2: a few warm iterations; thousands at 1 near the edge).

    """

    def __init__(
        self,
        prediction: Prediction,
        weights: AxisWeights,
        limits: AxisLimits,
        terminal: str = "capturable",
        reference_step_s: float = 0.05,
        objective_scale: float = 1e-2,
        angle_stride: int = 1,
        return_room_rad: float = MIN_ANGLE_ROOM_RAD,
        cp_inside_stride: int = 0,
    ) -> None:
        if terminal not in TERMINALS:
            raise ValueError(f"terminal must be one of {TERMINALS}, got {terminal!r}")
        self.prediction = prediction
        self.weights = weights
        self.limits = limits
        self.terminal = terminal
        self.return_room_rad = float(return_room_rad)
        pr = prediction
        N, n, m = pr.n_steps, pr.n_states, pr.n_inputs
        self.flywheel = n >= 7
        rho = pr.steps_s / reference_step_s

        # terminal conditions E x_N = t_ref * xi_ref
        rows, t_ref = [], []

        def cond(coeffs: dict[int, float], ref_coeff: float) -> None:
            e = np.zeros(n)
            for idx, val in coeffs.items():
                e[idx] = val
            rows.append(e)
            t_ref.append(ref_coeff)

        if terminal == "paper":
            cond({XI: 1.0}, 1.0)
            cond({C: 1.0}, 1.0)
            cond({P: 1.0}, 1.0)
            cond({TAU: 1.0 / limits.torque_Nm if limits.torque_Nm > 0 else 1.0}, 0.0)
        else:
            cond({XI: 1.0, P: -1.0}, 0.0)
            cond({TAU: 1.0 / limits.torque_Nm if limits.torque_Nm > 0 else 1.0}, 0.0)
            if self.flywheel:
                cond({H: 1.0 / max(limits.torque_Nm, 1.0)}, 0.0)  # momentum in units of tau_max * 1 s
        E = np.array(rows)
        self.terminal_targets = np.array(t_ref)
        n_term = len(rows)
        self.n_term = n_term
        n_u = N * m
        self.cp_inside = cp_inside_stride > 0
        # slack variables after the terminal slacks: sigma (flywheel angle), then sigma_cp (CP inside)
        self._i_sigma = n_u + n_term if self.flywheel else None
        self._i_sigma_cp = n_u + n_term + int(self.flywheel) if self.cp_inside else None
        n_z = n_u + n_term + int(self.flywheel) + int(self.cp_inside)
        self.n_u, self.n_z = n_u, n_z

        # cost in SI: 1/2 z' Hs z + g' z  (H = 2 * the quadratic form)
        q = np.zeros(n)
        q[XI] = weights.cp
        q[TAU] = weights.torque
        q[P] = weights.cop
        if self.flywheel:
            q[THETA] = weights.flywheel_angle
            q[H] = weights.flywheel_momentum
        Qbar = np.kron(rho, q)  # diagonal of the stacked state weight, shape (N n,)
        rbar = np.kron(rho, np.array([weights.cop_rate, weights.torque_rate]))
        # variables: the knots w_k = [p_k, tau_k], k = 1..N, not the rates: U = M w + L x0 with
        # u_k = (w_{k+1} - w_k) / T_k and w_0 = [p_0, tau_0] from x0 (a change of variables, same optimum;
        # the Hessian in knots is far better conditioned than in rates, and the CoP / torque bounds are
        # bounds on variables).
        M = np.zeros((n_u, n_u))
        for k in range(N):
            for j in range(m):
                M[k * m + j, k * m + j] = 1.0 / pr.steps_s[k]
                if k > 0:
                    M[k * m + j, (k - 1) * m + j] = -1.0 / pr.steps_s[k]
        L = np.zeros((n_u, n))
        L[0, P] = -1.0 / pr.steps_s[0]
        L[1, TAU] = -1.0 / pr.steps_s[0]
        self._M, self._L = M, L
        G = pr.gamma @ M
        Phi = pr.phi + pr.gamma @ L
        self._phi_w = Phi
        self._gamma_w = G
        Huu = 2.0 * (G.T * Qbar) @ G + 2.0 * (M.T * rbar) @ M
        H_si = np.zeros((n_z, n_z))
        H_si[:n_u, :n_u] = Huu
        H_si[n_u : n_u + n_term, n_u : n_u + n_term] = 2.0 * weights.terminal * np.eye(n_term)
        g_lin = np.zeros(n_z)
        if self._i_sigma is not None:
            H_si[self._i_sigma, self._i_sigma] = 2.0 * weights.angle_slack
            g_lin[self._i_sigma] = weights.angle_slack
        if self._i_sigma_cp is not None:
            H_si[self._i_sigma_cp, self._i_sigma_cp] = 2.0 * weights.cp_inside_slack
            g_lin[self._i_sigma_cp] = weights.cp_inside_slack
        self._g_x = 2.0 * (G.T * Qbar) @ Phi + 2.0 * (M.T * rbar) @ L  # g_w = g_x x0 - g_r xi_ref
        xi_sel = np.zeros(N * n)
        xi_sel[pr.rows(XI)] = 1.0
        xi_sel[pr.rows(P)] = 1.0  # the CoP's reference is the CP's
        self._g_r = 2.0 * (G.T * Qbar) @ xi_sel
        self._g_lin = g_lin

        # equality: E Gamma_N U + s = t - E Phi_N x0
        last = slice((N - 1) * n, N * n)
        A_si = np.zeros((n_term, n_z))
        A_si[:, :n_u] = E @ G[last]
        A_si[:, n_u : n_u + n_term] = np.eye(n_term)
        self._b_x = E @ Phi[last]

        # inequalities: the CoP and torque bounds are bounds on the knots (box constraints); the general rows
        # are the flywheel-angle bounds, softened by sigma
        blocks = [np.zeros((0, n_z))]
        if self.flywheel:
            # the angle is bounded at every ``angle_stride``-th knot, counted back from the last one
            self._theta_knots = np.arange(N - 1, -1, -angle_stride)[::-1]
            nk = len(self._theta_knots)
            Gt = G[pr.rows(THETA)][self._theta_knots]
            self._phi_theta = Phi[pr.rows(THETA)][self._theta_knots]
            # a per-knot angle offset d (build's theta_offset) adds 2 G_theta' (q_theta d) to the gradient
            self._g_theta = 2.0 * G[pr.rows(THETA)].T * (rho * weights.flywheel_angle)
            upper = np.zeros((nk, n_z))
            upper[:, :n_u] = Gt
            lower = upper.copy()
            upper[:, self._i_sigma], lower[:, self._i_sigma] = -1.0, 1.0
            blocks += [upper, lower]
        if self.cp_inside:
            # the CP at every ``cp_inside_stride``-th knot, counted back from the last one
            self._cp_knots = np.arange(N - 1, -1, -cp_inside_stride)[::-1]
            nc = len(self._cp_knots)
            self._phi_cp = Phi[pr.rows(XI)][self._cp_knots]
            upper = np.zeros((nc, n_z))
            upper[:, :n_u] = G[pr.rows(XI)][self._cp_knots]
            lower = upper.copy()
            upper[:, self._i_sigma_cp], lower[:, self._i_sigma_cp] = -1.0, 1.0
            blocks += [upper, lower]
        C_si = np.vstack(blocks)

        # scaling: unit Hessian diagonal, unit-norm constraint rows
        self.D = 1.0 / np.sqrt(np.diag(H_si))
        # slacks in units of SLACK_UNIT (mm, mrad), not by their (huge) weight: a unit-diagonal scaling
        # would give them columns of ~1e-7 and the solvers would see an (almost) infeasible problem
        self.D[n_u:] = SLACK_UNIT
        self.objective_scale = float(objective_scale)
        self._H = H_si * np.outer(self.D, self.D) * self.objective_scale
        A_s = A_si * self.D
        self._a_norm = np.linalg.norm(A_s, axis=1)
        self._A = A_s / self._a_norm[:, None]
        C_s = C_si * self.D
        self._c_norm = np.maximum(np.linalg.norm(C_s, axis=1), 1e-300)
        self._C = C_s / self._c_norm[:, None]
        self._l_box0 = np.full(n_z, -INF)
        self._u_box0 = np.full(n_z, INF)
        for i in (self._i_sigma, self._i_sigma_cp):
            if i is not None:
                self._l_box0[i] = 0.0  # sigma, sigma_cp >= 0
        self.n_eq, self.n_in = self._A.shape[0], self._C.shape[0]

    @property
    def cp_inside_knots(self) -> np.ndarray:
        """Indices into the plan's knots ``x_1 .. x_N`` of the CP-inside rows, shape ``(k,)`` (or none)."""
        return self._cp_knots if self.cp_inside else np.zeros(0, dtype=int)

    @property
    def hessian(self) -> np.ndarray:
        """The scaled Hessian (constant), shape ``(n, n)``."""
        return self._H

    def build(
        self,
        x0: np.ndarray,
        xi_ref: float,
        cop_bounds: tuple[float, float],
        torque_Nm: float | None = None,
        angle_rad: float | tuple[float, float] | None = None,
        terminal_cop_bounds: tuple[float, float] | None = None,
        theta_offset: np.ndarray | None = None,
        room_cap_rad: tuple[float, float] | None = None,
        cp_inside_bounds: tuple[float, float] | None = None,
    ) -> QpData:
        """Return the scaled QP for the initial state ``x0``.

        ``x0`` has shape ``(n_states,)`` (SI); ``xi_ref`` is the CP reference [m] and ``cop_bounds`` the CoP
        bounds ``(lo, hi)`` [m] of this axis; ``torque_Nm`` [N m] and ``angle_rad`` [rad] replace the
        constructor's limits for this solve (a split of a disc-shaped limit; the scaling keeps the
        constructor's); ``angle_rad`` may be ``(below, above)``: ``-below <= theta <= above``.
        ``terminal_cop_bounds`` ``(lo, hi)`` [m], inside ``cop_bounds``, bound the last knot's CoP instead:
        with the ``"capturable"`` terminal (``xi_N = p_N``) the plan then ends with the CP that far inside the
        edge, where the CoP can still drive it back and there is room to return the flywheel (a plan that
        ends with the CP on the edge and the flywheel at its angle limit ends where neither can move).
        ``theta_offset``, shape ``(N,)`` in [rad], is added to the predicted flywheel angle at each knot
        (the part of the angle's motion the model's ``H / I`` does not predict), in the cost and the bounds.
        An angle already near or past its bound is bounded at ``|theta_0|`` plus ``return_room_rad`` (at
        least 1 mrad), but never past ``room_cap_rad`` ``(below, above)`` [rad] (the physical lean left to
        this axis, where the bound is a split of it; ``None``: no room beyond 1 mrad).
        ``cp_inside_bounds`` ``(lo, hi)`` [m]: the CP-inside rows' bounds (built with ``cp_inside_stride``);
        ``None``: the rows are off for this solve (their slack then stays 0).
        """
        g = self._g_lin.copy()
        g[: self.n_u] += self._g_x @ x0 - self._g_r * xi_ref
        if theta_offset is not None and self.flywheel:
            g[: self.n_u] += self._g_theta @ theta_offset
        g *= self.D * self.objective_scale
        b = (self.terminal_targets * xi_ref - self._b_x @ x0) / self._a_norm
        lo, hi = cop_bounds
        tmax = self.limits.torque_Nm if torque_Nm is None else float(torque_Nm)
        l_box, u_box = self._l_box0.copy(), self._u_box0.copy()
        l_box[0 : self.n_u : 2], u_box[0 : self.n_u : 2] = lo, hi
        if terminal_cop_bounds is not None:
            l_box[self.n_u - 2] = max(lo, min(terminal_cop_bounds[0], hi))
            u_box[self.n_u - 2] = min(hi, max(terminal_cop_bounds[1], l_box[self.n_u - 2]))
        l_box[1 : self.n_u : 2], u_box[1 : self.n_u : 2] = -tmax, tmax
        l_box[: self.n_u] /= self.D[: self.n_u]
        u_box[: self.n_u] /= self.D[: self.n_u]
        l_rows, u_rows = [], []
        if self.flywheel:
            fth = self._phi_theta @ x0
            if theta_offset is not None:
                fth = fth + theta_offset[self._theta_knots]
            # never ask for less than the current angle (an angle inside the margin would force slack on
            # every knot and stall the return): the bound is relaxed to |theta_0| until the angle is back
            if angle_rad is None:
                below = above = self.limits.angle_rad
            elif isinstance(angle_rad, tuple):
                below, above = float(angle_rad[0]), float(angle_rad[1])
            else:
                below = above = float(angle_rad)
            theta0 = float(x0[THETA])
            cap_below, cap_above = (-INF, -INF) if room_cap_rad is None else room_cap_rad
            room = self.return_room_rad
            above = max(above, theta0 + MIN_ANGLE_ROOM_RAD, min(theta0 + room, cap_above))
            below = max(below, -theta0 + MIN_ANGLE_ROOM_RAD, min(-theta0 + room, cap_below))
            nk = len(fth)
            l_rows += [np.full(nk, -INF), -below - fth]
            u_rows += [above - fth, np.full(nk, INF)]
        if self.cp_inside:
            nc = len(self._cp_knots)
            if cp_inside_bounds is None:
                l_rows += [np.full(2 * nc, -INF)]
                u_rows += [np.full(2 * nc, INF)]
            else:
                fxi = self._phi_cp @ x0
                l_rows += [np.full(nc, -INF), float(cp_inside_bounds[0]) - fxi]
                u_rows += [float(cp_inside_bounds[1]) - fxi, np.full(nc, INF)]
        if l_rows:
            l_si, u_si = np.concatenate(l_rows), np.concatenate(u_rows)
            finite_l, finite_u = np.abs(l_si) < INF, np.abs(u_si) < INF
            l = np.where(finite_l, l_si / self._c_norm, -INF)  # noqa: E741
            u = np.where(finite_u, u_si / self._c_norm, INF)
        else:
            l = u = np.zeros(0)  # noqa: E741
        return QpData(self._H, g, self._A, b, self._C, l, u, l_box, u_box)

    def unscale(self, z_scaled: np.ndarray, x0: np.ndarray) -> AxisPlan:
        """Turn a scaled solution into inputs, predicted states and slacks (SI)."""
        z = self.D * z_scaled
        pr = self.prediction
        U = self._M @ z[: self.n_u] + self._L @ x0
        X = pr.phi @ x0 + pr.gamma @ U
        slack = z[self.n_u : self.n_u + self.n_term]
        sigma = float(z[self._i_sigma]) if self._i_sigma is not None else 0.0
        sigma_cp = float(z[self._i_sigma_cp]) if self._i_sigma_cp is not None else 0.0
        return AxisPlan(
            U.reshape(pr.n_steps, N_INPUTS), X.reshape(pr.n_steps, pr.n_states), slack, sigma, sigma_cp
        )


@dataclass(frozen=True)
class SolveResult:
    """One solve of the workspace.

    Attributes:
        z: the scaled solution, shape ``(n,)``.
        status: ProxQP status name (``"PROXQP_SOLVED"`` when it succeeded).
        iterations: ProxQP iterations.
        solve_us: wall time of the solve call(s), in [us].
        fallback: ``"none"``, ``"cold"`` (the warm start failed, a cold solve succeeded) or ``"failed"``.

    """

    z: np.ndarray
    status: str
    iterations: int
    solve_us: float
    fallback: str

    @property
    def ok(self) -> bool:
        """Whether a solution was found (warm or cold)."""
        return self.fallback != "failed"


def polish(data: QpData, z: np.ndarray, z_mult: np.ndarray, tol: float) -> np.ndarray | None:
    """Re-solve the KKT system of the active set of an approximate solution: an exact refinement.

    The exact solution of the equality-constrained problem on the active set depends only on the data and
    on that (discrete) set, not on the rounding of the iterations that found it. It was the workaround for
    proxsuite's vectorised builds, whose results follow the heap layout; the package now solves with the
    plain build (:mod:`surena_sim.proxsuite_build`), which is reproducible by itself, so the workspace no
    longer polishes by default (``use_polish``): it costs more than the solve.

    Args:
        data: the QP.
        z: ProxQP's solution, shape ``(n,)``.
        z_mult: ProxQP's inequality multipliers, shape ``(n_in + n,)`` (the rows of ``C``, then the bounds;
            positive on an active upper bound, negative on a lower one, exactly 0 when inactive).
        tol: primal tolerance of the check, in the scaled units.

    Returns:
        The refined solution, shape ``(n,)``, or ``None`` when the active set does not give a solution that
        satisfies the constraints and the multipliers' signs within ``tol`` (the caller keeps ``z``).

    """
    n, n_in = data.n, len(data.l)
    mult_c, mult_box = z_mult[:n_in], z_mult[n_in:]
    active_tol = 1e-9  # multipliers of inactive constraints are exactly 0; weakly active ones may stay free
    hi_c, lo_c = mult_c > active_tol, mult_c < -active_tol
    hi_x, lo_x = mult_box > active_tol, mult_box < -active_tol
    fixed = hi_x | lo_x
    free = ~fixed
    z_fixed = np.where(hi_x, data.u_box, data.l_box)[fixed]
    act_c = hi_c | lo_c
    E = np.vstack([data.A, data.C[act_c]])
    e = np.concatenate([data.b, np.where(hi_c, data.u, data.l)[act_c]]) - E[:, fixed] @ z_fixed
    E_free = E[:, free]
    n_free, n_rows = int(free.sum()), E.shape[0]
    kkt = np.zeros((n_free + n_rows, n_free + n_rows))
    kkt[:n_free, :n_free] = data.H[np.ix_(free, free)]
    kkt[:n_free, n_free:] = E_free.T
    kkt[n_free:, :n_free] = E_free
    rhs = np.concatenate([-data.g[free] - data.H[np.ix_(free, fixed)] @ z_fixed, e])
    try:
        sol = np.linalg.solve(kkt, rhs)
    except np.linalg.LinAlgError:
        return None
    z_new = np.empty(n)
    z_new[free], z_new[fixed] = sol[:n_free], z_fixed
    lam = sol[n_free:]
    # the bounds' multipliers from stationarity: H z + g + E' lam + mu = 0
    mu = -(data.H[fixed] @ z_new + data.g[fixed] + E[:, fixed].T @ lam)
    lam_c = lam[len(data.b) :]
    cz = data.C @ z_new
    ok = (
        np.all(np.isfinite(z_new))
        and np.all(z_new >= data.l_box - tol)
        and np.all(z_new <= data.u_box + tol)
        and np.all(cz >= data.l - tol)
        and np.all(cz <= data.u + tol)
        and np.all(np.abs(data.A @ z_new - data.b) <= tol)
        and np.all(np.where(hi_x[fixed], mu, -mu) >= -tol)
        and np.all(np.where(hi_c[act_c], lam_c, -lam_c) >= -tol)
        and np.max(np.abs(z_new - z), initial=0.0) <= 1e3 * tol
    )
    return z_new if ok else None


def _daqp_solve(data: QpData) -> np.ndarray | None:
    """Cold solve with daqp (a dual active-set solver), or ``None`` if daqp is missing or fails."""
    try:
        import daqp
    except ImportError:
        return None
    from ctypes import c_int

    A = np.vstack([data.A, data.C])
    bu = np.minimum(np.concatenate([data.u_box, data.b, data.u]), 1e30)
    bl = np.maximum(np.concatenate([data.l_box, data.b, data.l]), -1e30)
    sense = np.concatenate([np.zeros(data.n), np.full(len(data.b), 5), np.zeros(len(data.l))]).astype(c_int)
    x, _, flag, _ = daqp.solve(data.H, data.g, A, bu, bl, sense)
    return np.asarray(x, dtype=float) if flag == 1 else None


class ProxQpWorkspace:
    """A persistent dense ProxQP solver for a QP of fixed size and fixed ``H``, ``A``, ``C``.

    The first solve calls ``init``; later ones ``update`` the vectors and warm start from the previous
    result. A solve whose status is not ``PROXQP_SOLVED`` falls back to a cold solve: by daqp (an active-set
    solver, fast and robust on the nearly degenerate QPs at the edge of capturability, where ProxQP's
    augmented Lagrangian may need thousands of iterations) when it is installed, else by ProxQP from
    scratch; the next solve then starts ProxQP cold. If that fails too the result is marked ``failed`` (the
    caller decides what to command). ``eps_abs`` is not loosened (NOTES numerics); ``max_iter`` (outer
    iterations) is kept small so that a failing warm solve costs little. ``use_polish`` refines every ProxQP
    solution on its active set (:func:`polish`); off by default: with proxsuite's plain build
    (:mod:`surena_sim.proxsuite_build`) the solves are reproducible across processes without it.
    """

    def __init__(self, n: int, n_eq: int, n_in: int, eps_abs: float = 1e-7, max_iter: int = 30) -> None:
        self._qp = proxqp.dense.QP(n, n_eq, n_in, True)
        self._qp.settings.eps_abs = eps_abs
        self._qp.settings.eps_rel = 0.0
        self._qp.settings.max_iter = max_iter
        self._qp.settings.max_iter_in = 200
        self.max_iter = max_iter
        self._qp.settings.verbose = False
        # the MPC's QPs are feasible by construction (slacks): an infeasibility report is a false alarm of the
        # detection on a nearly degenerate problem, so make the detection all but inert
        self._qp.settings.eps_primal_inf = 1e-14
        self._qp.settings.eps_dual_inf = 1e-14
        self._initialised = False
        self._cold_next = False
        self.use_daqp_fallback = True
        # refine every ProxQP solution on its active set (see :func:`polish`)? The plain build needs no
        # refinement to be reproducible, and the refinement costs twice the solve
        self.use_polish = False
        self.polish_tol = 10.0 * eps_abs
        self.n_cold = 0
        self.n_failed = 0
        self.n_unpolished = 0

    def solve(self, data: QpData) -> SolveResult:
        """Solve ``data`` (its matrices must be the ones of the first call), warm-started."""
        qp = self._qp
        t0 = time.perf_counter()
        if not self._initialised or self._cold_next:
            qp.settings.initial_guess = proxqp.InitialGuess.NO_INITIAL_GUESS
            qp.init(data.H, data.g, data.A, data.b, data.C, data.l, data.u, data.l_box, data.u_box)
            self._initialised = True
            self._cold_next = False
        else:
            qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            qp.update(g=data.g, b=data.b, l=data.l, u=data.u, l_box=data.l_box, u_box=data.u_box)
        qp.solve()
        status = qp.results.info.status
        iters = int(qp.results.info.iter)
        z = np.array(qp.results.x, copy=True)
        fallback = "none"
        status_name = str(status).rsplit(".", 1)[-1]
        solved = status == proxqp.QPSolverOutput.PROXQP_SOLVED and bool(np.all(np.isfinite(z)))
        if solved:
            z = self._polished(data, z)
        else:
            self.n_cold += 1
            fallback = "cold"
            self._cold_next = True
            x = _daqp_solve(data) if self.use_daqp_fallback else None
            if x is not None:
                z, status_name = x, f"{status_name}->DAQP_SOLVED"
            else:
                qp.settings.initial_guess = proxqp.InitialGuess.NO_INITIAL_GUESS
                qp.init(data.H, data.g, data.A, data.b, data.C, data.l, data.u, data.l_box, data.u_box)
                qp.solve()
                iters += int(qp.results.info.iter)
                z = np.array(qp.results.x, copy=True)
                status_name = str(qp.results.info.status).rsplit(".", 1)[-1]
                if qp.results.info.status != proxqp.QPSolverOutput.PROXQP_SOLVED or not np.all(
                    np.isfinite(z)
                ):
                    self.n_failed += 1
                    fallback = "failed"
                else:
                    z = self._polished(data, z)
        solve_us = (time.perf_counter() - t0) * 1e6
        return SolveResult(z, status_name, iters, solve_us, fallback)

    def _polished(self, data: QpData, z: np.ndarray) -> np.ndarray:
        """ProxQP's solution ``z`` refined by :func:`polish`, or ``z`` itself where that fails."""
        if not self.use_polish:
            return z
        refined = polish(data, z, np.asarray(self._qp.results.z), self.polish_tol)
        if refined is None:
            self.n_unpolished += 1
            return z
        return refined
