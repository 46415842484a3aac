"""inertia.py SCEN ANGLE FORCE: log H and torso tilt rate from the controller's estimate; fit I per axis."""
import sys
import numpy as np
import surena_controllers.cp_mpc.controller as cc
from surena_sim.scenario import load_scenario
from surena_sim.stress import sweep
from surena_sim import runner
rec = []
orig = cc.CpMpcController.step
def step(self, est):
    rec.append((est.time_s, *np.asarray(est.angular_momentum_about_com_in_world)[:2], *np.asarray(est.torso_tilt_rate_in_world)[:2], *np.asarray(est.torso_tilt_in_world)[:2]))
    return orig(self, est)
cc.CpMpcController.step = step
scen, angle, force = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
base = load_scenario(scen, sys.argv[4:])
st = sweep.StressSettings(controller=base.controller.name)
s = sweep.stress_scenario(base, st, angle, st.durations_s[0], force)
r = runner.run(s, out_dir=None, write_outputs=False, progress=False)
print(r.recovered, r.summary.get("failure"))
a = np.array(rec)
np.save('/work/s21/inertia_%s_%g_%g.npy' % (scen, angle, force), a)
t = a[:, 0]
for lo, hi in ((1.0, 1.3), (1.0, 1.6), (1.6, 2.5), (2.5, 4.0)):
    m = (t >= lo) & (t < hi)
    for k, name in ((0, 'x'), (1, 'y')):
        H, w = a[m, 1 + k], a[m, 3 + k]
        I = float(H @ w / (w @ w))
        print(f'{lo}-{hi} axis {name}: I_fit {I:6.2f}  max|H| {np.abs(H).max():6.1f} max|w| {np.abs(w).max():5.2f}')
for row in a[::100][10:40]:
    print(' '.join(f'{v:8.3f}' for v in row), ' H/I model rate x,y:', round(row[1]/9.0557,3), round(row[2]/11.2988,3))
