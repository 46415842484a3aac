"""contacts.py SCEN ANGLE FORCE T0 T1 [k=v..]: stress run; log MuJoCo contacts (geom pair, normal force) in [T0,T1]."""
import sys
import numpy as np
import mujoco
from surena_sim import runner
from surena_sim.plants import mujoco as mp
from surena_sim.scenario import load_scenario
from surena_sim.stress import sweep
scen, angle, force, t0, t1 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
orig = mp.MujocoPlant.step
def step(self, command, pushes):
    out = orig(self, command, pushes)
    m, d = self.model, self.data
    if t0 <= d.time <= t1:
        f6 = np.zeros(6)
        items = []
        for i in range(d.ncon):
            c = d.contact[i]
            mujoco.mj_contactForce(m, d, i, f6)
            n1 = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, c.geom1) or f"g{c.geom1}"
            n2 = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, c.geom2) or f"g{c.geom2}"
            b1 = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[c.geom1])
            b2 = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[c.geom2])
            items.append(f"{b1}/{n1}-{b2}/{n2}:{f6[0]:.0f}N d={c.dist*1000:.1f}mm")
        items = [x for x in items if "terrain/rock-right_foot/right_sole" not in x and "floor-" not in x[:20]]
        if items:
            print(f"{d.time:.3f}", "; ".join(items))
    return out
mp.MujocoPlant.step = step
import os
if os.environ.get("LIFTED"):
    from surena_sim import leg_clearance
    _o = leg_clearance.LegClearance.__init__
    def _i(self, *a, **kw):
        if kw.get("geom_model") is not None:
            kw["lifted_min_depth"] = 0
        _o(self, *a, **kw)
    leg_clearance.LegClearance.__init__ = _i
base = load_scenario(scen, sys.argv[6:])
st = sweep.StressSettings(controller=base.controller.name)
s = sweep.stress_scenario(base, st, angle, st.durations_s[0], force)
r = runner.run(s, out_dir="/tmp/contacts_run", progress=False)
print(r.recovered, r.summary.get("failure"))
