"""The per-axis LIPM + flywheel model of the capture-point MPC: dynamics, exact discretisation, condensing.

One horizontal axis ``a`` (x sagittal or y lateral) of the reduced model, state and input

    X = [c, xi, p, tau, F, H, theta]        U = [pdot, taudot]

with ``c`` the CoM, ``xi = c + cdot / omega`` the capture point, ``p`` the CoP, ``tau`` the flywheel torque
*as it acts on this axis' CMP* (``cmp = p + tau / Fz``: ``tau = Hdot_y`` for x, ``tau = -Hdot_x`` for y),
``F`` the external push, ``H`` the flywheel angular momentum (``Hdot = tau``) and ``theta`` its angle
(``theta_dot = H / I``). The paper's model (its eq. 10-11) is the first five states; the last two are the
flywheel limits this package adds (NOTES erratum 7). Continuous dynamics::

    cdot     = omega (xi - c)
    xidot    = omega (xi - p - tau / Fz) + F / (m omega)
    pdot     = u_0
    taudot   = u_1
    Fdot     = -F / push_decay_s          (0 for a push held constant; see PushModel)
    Hdot     = tau
    thetadot = H / I

The discretisation is exact for inputs held constant over a step (zero-order hold): ``expm`` of the
augmented matrix ``[[A, B], [0, 0]] T`` (NOTES erratum 1: the paper's forward-Euler ``A`` drops a factor
``T`` on the push). Steps may differ in length (a fine first step, then growing): see :func:`horizon_steps`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

# State indices, per axis.
C, XI, P, TAU, F, H, THETA = range(7)
STATE_NAMES = ("c", "xi", "p", "tau", "F", "H", "theta")
N_INPUTS = 2
PDOT, TAUDOT = 0, 1

PUSH_MODELS = ("first_step", "decay", "hold")


@dataclass(frozen=True)
class AxisModel:
    """Continuous LIPM + flywheel model of one horizontal axis.

    Attributes:
        omega_radps: LIPM natural frequency ``sqrt(g / z)``, in [1/s].
        mass_kg: robot mass, in [kg].
        gravity_mps2: gravity, in [m/s^2] (``Fz = m g``).
        inertia_kgm2: flywheel inertia about the axis the torque turns it, in [kg m^2].
        with_flywheel: include the flywheel states ``H`` and ``theta`` (7 states) or not (the paper's 5).
        push_model: how the estimated push evolves over the horizon: ``"first_step"`` (held over the first
            step, then zero: the paper's ``mu``), ``"decay"`` (decays as ``exp(-t / push_decay_s)``) or
            ``"hold"`` (held constant over the whole horizon).
        push_decay_s: decay time constant of the ``"decay"`` model, in [s].

    """

    omega_radps: float
    mass_kg: float
    gravity_mps2: float
    inertia_kgm2: float
    with_flywheel: bool = True
    push_model: str = "decay"
    push_decay_s: float = 0.05

    def __post_init__(self) -> None:
        if self.push_model not in PUSH_MODELS:
            raise ValueError(f"push_model must be one of {PUSH_MODELS}, got {self.push_model!r}")
        if self.push_model == "decay" and not self.push_decay_s > 0:
            raise ValueError(f"push_decay_s must be > 0, got {self.push_decay_s}")

    @property
    def n_states(self) -> int:
        """7 with the flywheel states, 5 without."""
        return 7 if self.with_flywheel else 5

    @property
    def normal_force_N(self) -> float:
        """``Fz = m g``, in [N]."""
        return self.mass_kg * self.gravity_mps2

    def continuous(self) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time ``(A, B)``: ``A`` shape ``(n, n)``, ``B`` shape ``(n, 2)``, SI units."""
        n = self.n_states
        w = self.omega_radps
        A = np.zeros((n, n))
        B = np.zeros((n, N_INPUTS))
        A[C, C], A[C, XI] = -w, w
        A[XI, XI], A[XI, P], A[XI, TAU], A[XI, F] = w, -w, -w / self.normal_force_N, 1.0 / (self.mass_kg * w)
        if self.push_model == "decay":
            A[F, F] = -1.0 / self.push_decay_s
        B[P, PDOT] = 1.0
        B[TAU, TAUDOT] = 1.0
        if self.with_flywheel:
            A[H, TAU] = 1.0
            A[THETA, H] = 1.0 / self.inertia_kgm2
        return A, B

    def discrete(self, step_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact zero-order-hold discretisation over ``step_s`` [s]: ``(Ad, Bd)``, shapes (n, n), (n, 2).

        The push of the ``"first_step"`` model is not zeroed here (see :func:`step_matrices`).
        """
        A, B = self.continuous()
        return zoh(A, B, step_s)


def zoh(A: np.ndarray, B: np.ndarray, step_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation: ``expm([[A, B], [0, 0]] T)`` split into ``(Ad, Bd)``."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = scipy.linalg.expm(M * step_s)
    return E[:n, :n].copy(), E[:n, n:].copy()


def horizon_steps(horizon_s: float, n_steps: int, first_step_s: float) -> np.ndarray:
    """Step lengths of a horizon: ``n_steps`` steps summing to ``horizon_s``, growing geometrically.

    The first step is ``first_step_s``; the steps are uniform when ``first_step_s * n_steps == horizon_s``.

    Args:
        horizon_s: horizon length, in [s].
        n_steps: number of steps N >= 1.
        first_step_s: first step, in [s], ``0 < first_step_s <= horizon_s / n_steps``.

    Returns:
        Step lengths, shape ``(N,)`` in [s].

    """
    if n_steps < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps}")
    uniform = horizon_s / n_steps
    if not 0 < first_step_s <= uniform * (1 + 1e-9):
        raise ValueError(f"first step must be in (0, horizon / N = {uniform:.4g}] s, got {first_step_s}")
    if abs(first_step_s - uniform) <= 1e-12 * uniform or n_steps == 1:
        return np.full(n_steps, uniform)
    # ratio r > 1 with first * (r^N - 1) / (r - 1) = horizon, by bisection on the monotone sum
    target = horizon_s / first_step_s
    lo, hi = 1.0 + 1e-12, 2.0
    while (hi**n_steps - 1) / (hi - 1) < target:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if (mid**n_steps - 1) / (mid - 1) < target:
            lo = mid
        else:
            hi = mid
    steps = first_step_s * (0.5 * (lo + hi)) ** np.arange(n_steps)
    return steps * (horizon_s / steps.sum())


def step_matrices(model: AxisModel, steps_s: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per-step discrete ``(A_k, B_k)`` over a horizon, ``x_{k+1} = A_k x_k + B_k u_k``.

    For the ``"first_step"`` push model the push acts over step 0 only: ``A_0``'s push row is zeroed, so
    ``x_1`` carries no push (the paper's ``mu``), while step 0 integrates it exactly.
    """
    out = []
    cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    for k, T in enumerate(np.asarray(steps_s, dtype=float)):
        if T not in cache:
            cache[T] = model.discrete(T)
        Ad, Bd = cache[T]
        Ad = Ad.copy()
        if model.push_model == "first_step" and k == 0:
            Ad[F, :] = 0.0
        out.append((Ad, Bd.copy()))
    return out


@dataclass(frozen=True)
class Prediction:
    """Condensed prediction over a horizon: ``Xhat = Phi x0 + Gamma Uhat``.

    Attributes:
        phi: shape ``(N n, n)``; rows ``k n : (k+1) n`` give ``x_{k+1}``.
        gamma: shape ``(N n, N m)``, block lower triangular; column block ``j`` is input ``u_j``.
        steps_s: step lengths, shape ``(N,)`` in [s].
        n_states: ``n``.
        n_inputs: ``m``.

    """

    phi: np.ndarray
    gamma: np.ndarray
    steps_s: np.ndarray
    n_states: int
    n_inputs: int

    @property
    def n_steps(self) -> int:
        """Horizon length N in steps."""
        return len(self.steps_s)

    def rows(self, state: int) -> slice:
        """Row selector of one state component over ``k = 1..N`` (a strided slice of ``phi``, ``gamma``)."""
        return slice(state, self.n_steps * self.n_states, self.n_states)


def condense(matrices: list[tuple[np.ndarray, np.ndarray]]) -> Prediction:
    """Condense per-step ``(A_k, B_k)`` into :class:`Prediction` (recursively, no matrix powers)."""
    N = len(matrices)
    n, m = matrices[0][1].shape
    phi = np.zeros((N * n, n))
    gamma = np.zeros((N * n, N * m))
    prev_phi = np.eye(n)
    for k, (Ad, Bd) in enumerate(matrices):
        rk = slice(k * n, (k + 1) * n)
        phi[rk] = Ad @ prev_phi
        if k > 0:
            gamma[rk, : k * m] = Ad @ gamma[(k - 1) * n : k * n, : k * m]
        gamma[rk, k * m : (k + 1) * m] = Bd
        prev_phi = phi[rk]
    steps = np.full(N, np.nan)
    return Prediction(phi, gamma, steps, n, m)


def build_prediction(model: AxisModel, steps_s: np.ndarray) -> Prediction:
    """Discretise ``model`` over ``steps_s`` and condense it."""
    pred = condense(step_matrices(model, steps_s))
    return Prediction(
        pred.phi, pred.gamma, np.asarray(steps_s, dtype=float).copy(), pred.n_states, pred.n_inputs
    )
