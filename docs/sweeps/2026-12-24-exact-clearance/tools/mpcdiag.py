"""mpcdiag.py SCEN ANGLE FORCE T0,T1 [wbc.k=v]: cp_mpc axis states and plan at given times."""
import sys, dataclasses
import numpy as np
from surena_sim import wholebody, runner
from surena_sim.scenario import load_scenario
from surena_sim.stress import sweep
import surena_controllers.cp_mpc.controller as C
scen, angle, force = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
times = [float(t) for t in sys.argv[4].split(',')]
wbc = {k[4:].split('=')[0]: float(k.split('=')[1]) for k in sys.argv[5:] if k.startswith('wbc.')}
orig = wholebody.WholeBodyLayer.__init__
def init(self, *a, gains=None, **kw):
    orig(self, *a, gains=dataclasses.replace(gains or wholebody.WholeBodyGains(), **wbc), **kw)
wholebody.WholeBodyLayer.__init__ = init
os_ = C.CpMpcController._solve
def solve(self, estimate, force, t):
    hit = any(abs(t - tt) < 0.005 for tt in times)
    self.record_qps = hit
    if hit: self.recorded_qps = []
    out = os_(self, estimate, force, t)
    if hit:
        for ax in self.axes:
            x0 = self._axis_state(estimate, ax.index, force)
            pl = ax.plan
            print(f"t={t:.3f} axis {ax.index} x0={np.round(x0,3)} angle_lim={self._axis_angle[ax.index]} tau_lim={self._axis_torque[ax.index]:.0f}")
            if ax.index == 0:
                data = [d for i, d in self.recorded_qps if i == 0][-1]
                import scipy.optimize as so
                # dense check of the QP optimum with an independent solver (box + ineq via SLSQP is slow); use cvx-like KKT via proxsuite dense cold
                import proxsuite
                n = data.H.shape[0]
                qp = proxsuite.proxqp.dense.QP(n, data.A.shape[0], data.C.shape[0], True)
                qp.settings.eps_abs = 1e-9; qp.settings.eps_rel = 0; qp.settings.max_iter = 10000
                qp.init(data.H, data.g, data.A, data.b, data.C, data.l, data.u, data.l_box, data.u_box)
                qp.solve()
                cold = ax.qp.unscale(qp.results.x, x0)
                print("   COLD theta", np.round(cold.states[::3, -1], 3), qp.results.info.status)
                print("   COLD tau", np.round(cold.states[::3, 3], 1))
                obj = lambda z: 0.5*z@data.H@z + data.g@z
                print("   obj cold", obj(qp.results.x))
                lo_, hi_ = self.usable_support(estimate.support).bounds()
                for ang in [(1.3, 1.3), (0.13, 0.13), (0.5,0.5)]:
                    d2 = ax.qp.build(x0, float(self.usable_support(estimate.support).center_in_world[0]), (float(lo_[0]), float(hi_[0])), torque_Nm=190.0, angle_rad=ang)
                    qp.init(d2.H, d2.g, d2.A, d2.b, d2.C, d2.l, d2.u, d2.l_box, d2.u_box); qp.solve()
                    pl2 = ax.qp.unscale(qp.results.x, x0)
                    print("   ang", ang, "theta", np.round(pl2.states[::3, -1], 3), "sigma", pl2.angle_slack_rad)
            if pl is not None:
                st = pl.states
                print("   plan theta", np.round(st[::3, -1], 3), "\n   plan tau", np.round(st[::3, 3], 1), "\n   plan xi", np.round(st[::3,1],3))
    return out
C.CpMpcController._solve = solve
base = load_scenario(scen, [k for k in sys.argv[5:] if not k.startswith('wbc.')])
st = sweep.StressSettings(controller=base.controller.name)
s = sweep.stress_scenario(base, st, angle, st.durations_s[0], force)
r = runner.run(s, progress=False)
print(r.recovered, r.summary.get("failure"))
