"""limits.py SCEN ANGLE FORCE T0 T1 EVERY [k=v..]: stress run; print joints near their range and saturated motors."""
import sys
import numpy as np
import mujoco
from surena_sim import runner
from surena_sim.plants import mujoco as mp
from surena_sim.scenario import load_scenario
from surena_sim.stress import sweep
scen, angle, force, t0, t1, every = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
import os
FULL = bool(os.environ.get("FULL"))
orig = mp.MujocoPlant.step
last = [-1.0]
def step(self, command, pushes):
    out = orig(self, command, pushes)
    m, d = self.model, self.data
    if t0 <= d.time <= t1 and d.time - last[0] >= every - 1e-9:
        last[0] = d.time
        items = []
        for j in range(m.njnt):
            if m.jnt_limited[j] and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
                q = d.qpos[m.jnt_qposadr[j]]
                lo, hi = m.jnt_range[j]
                if q < lo + 0.05 or q > hi - 0.05:
                    items.append(f"J {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)} {q:.3f} [{lo:.2f},{hi:.2f}]")
        for a in range(m.nu):
            lo, hi = m.actuator_ctrlrange[a]
            f = d.actuator_force[a]
            if f > 0.97 * hi or f < 0.97 * lo:
                items.append(f"M {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a)} {f:.0f}")
        if FULL:
            qs = " ".join(f"{mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)}={d.qpos[m.jnt_qposadr[j]]:.2f}/{d.qfrc_actuator[m.jnt_dofadr[j]]:.0f}" for j in range(1, m.njnt))
            print(f"{d.time:.3f} FULL", qs)
        print(f"{d.time:.3f}", "; ".join(items))
    return out
mp.MujocoPlant.step = step
import dataclasses
from surena_sim import wholebody
wbc = {}
rest = []
for k in sys.argv[7:]:
    if k.startswith('wbc.'):
        n, v = k[4:].split('=')
        wbc[n] = int(v) if v.isdigit() else float(v)
    else:
        rest.append(k)
_oi = wholebody.WholeBodyLayer.__init__
def _init(self, *a, gains=None, **kw):
    gains = dataclasses.replace(gains or wholebody.WholeBodyGains(), **wbc)
    _oi(self, *a, gains=gains, **kw)
wholebody.WholeBodyLayer.__init__ = _init
base = load_scenario(scen, rest)
st = sweep.StressSettings(controller=base.controller.name)
s = sweep.stress_scenario(base, st, angle, st.durations_s[0], force)
r = runner.run(s, out_dir="/tmp/limits_run", progress=False)
print(r.recovered, r.summary.get("failure"))
