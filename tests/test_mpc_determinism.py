"""The MPC is reproducible bit for bit across processes, and the optional active-set polish is exact.

With proxsuite's AVX-512 build the same scenario run in two processes with different ``PYTHONHASHSEED`` (a
different heap history) gave trace files differing by ~1e-11 from the first solve after the push; the
package now solves with proxsuite's plain build (``surena_sim.proxsuite_build``), whose results do not
follow the heap layout. ``qp.polish`` (refinement on the active set, off by default) stays available.
"""

import os
import subprocess
import sys
from ctypes import c_int

import numpy as np
import pytest
from surena_controllers.cp_mpc import CpMpcController
from surena_controllers.cp_mpc.qp import ProxQpWorkspace, polish

from surena_sim.state import RobotParams

ROBOT = RobotParams.table_i()

_RUN = """
import sys
import numpy as np
import surena_sim
# shift the heap layout further (ProxQP's buffers move by 16-byte steps): kept alive for the run
ballast = [np.empty(1) for _ in range(int(sys.argv[2]))]
surena_sim.run(
    "paper-rock",
    overrides=['sim.plant="lipm"', "duration=2.5", "sim.allow_short=true"],
    write_outputs=True,
    out_dir=sys.argv[1],
    progress=False,
)
"""


def _run_in_subprocess(out_dir, hash_seed: int, ballast: int) -> bytes:
    env = dict(os.environ, PYTHONHASHSEED=str(hash_seed), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    subprocess.run(
        [sys.executable, "-c", _RUN, str(out_dir), str(ballast)],
        env=env,
        check=True,
        capture_output=True,
        timeout=600,
    )
    return (out_dir / "trace.csv").read_bytes()


@pytest.mark.slow
def test_lipm_paper_rock_trace_identical_across_hash_seeds(tmp_path):
    """Different hash seeds and heap ballast: before the fix about half such pairs differed."""
    traces = [_run_in_subprocess(tmp_path / f"run{k}", hash_seed=k + 1, ballast=k) for k in range(4)]
    assert len(traces[0].splitlines()) > 2500  # 2.5 s at 1 kHz: the push at 1 s and 1.5 s of solves after it
    for k, trace in enumerate(traces[1:], start=1):
        assert trace == traces[0], f"run {k} (PYTHONHASHSEED={k + 1}) differs from run 0"


def _daqp(d):
    daqp = pytest.importorskip("daqp")
    A = np.vstack([d.A, d.C])
    bu = np.minimum(np.concatenate([d.u_box, d.b, d.u]), 1e30)
    bl = np.maximum(np.concatenate([d.l_box, d.b, d.l]), -1e30)
    sense = np.concatenate([np.zeros(d.n), np.full(len(d.b), 5), np.zeros(len(d.l))]).astype(c_int)
    x, _, flag, _ = daqp.solve(d.H, d.g, A, bu, bl, sense)
    assert flag == 1
    return np.asarray(x)


def test_polish_matches_daqp_and_ignores_rounding_noise():
    """On states that push the CP past the CoP limits (active bounds): exact, and noise-free.

    The box angle limit keeps the QP of this check what it was written for (1.48 rad per axis, the CoP and
    torque bounds active; the default disc's diagonal split before a push, 1.04 rad, adds angle rows).
    """
    ctl = CpMpcController({"angle_limit_shape": "box"}, ROBOT)
    axis = ctl.axes[0]
    ws = ProxQpWorkspace(axis.qp.n_z, axis.qp.n_eq, axis.qp.n_in)
    ws.use_polish = False
    rng = np.random.default_rng(3)
    n_with_bounds = 0
    for _ in range(8):
        xi = rng.uniform(0.06, 0.1) * rng.choice([-1.0, 1.0])
        x0 = np.array([0.5 * xi, xi, 0.0, 0.0, rng.uniform(-50, 50), 0.0, 0.0])
        d = axis.qp.build(x0, 0.0, (-0.05, 0.05))
        res = ws.solve(d)
        assert res.ok and res.fallback == "none", res.status
        mult = np.asarray(ws._qp.results.z).copy()
        refined = polish(d, res.z, mult, ws.polish_tol)
        assert refined is not None
        n_with_bounds += int(np.any(mult[len(d.l) :] != 0.0))
        # an independent active-set solver agrees with the refined solution (scaled units)
        np.testing.assert_allclose(refined, _daqp(d), atol=1e-6)
        # rounding-level perturbations of ProxQP's answer (another heap layout) change nothing, bit for bit
        noisy_z = res.z * (1.0 + 1e-11 * rng.standard_normal(res.z.shape))
        noisy_mult = mult * (1.0 + 1e-11 * rng.standard_normal(mult.shape))
        again = polish(d, noisy_z, noisy_mult, ws.polish_tol)
        assert again is not None and again.tobytes() == refined.tobytes()
    assert n_with_bounds >= 4
