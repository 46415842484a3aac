"""contacts.py SCEN ANGLE FORCE OUT [k=v ...]: one stress run (as the map runs it) printing its verdict, then
the leg-clearance rows of every tick from T0 to T1 s (environment, default 1.8-1.95: distance, rate m/s,
drift m/s^2 per row) and every leg-leg contact (time, bodies, penetration, normal force). Run it from a
checkout (PYTHONPATH=CHECKOUT:CHECKOUT/.pp)."""
import sys
import mujoco
import numpy as np
from surena_sim import runner
from surena_sim.plants import mujoco as pm
from surena_sim.scenario import load_scenario
from surena_sim.stress import sweep
scen, angle, force, out = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
rest = sys.argv[5:]
log = []
cls = [c for c in vars(pm).values() if isinstance(c, type) and hasattr(c, "step") and hasattr(c, "_make_estimate")][0]
orig = cls.step
def leg_side(m, b):
    while b > 0:
        n = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or ""
        if n in ("left_hip_yaw_link", "l_hip_yaw_link") or n.startswith("left_hip"): return "L"
        if n in ("right_hip_yaw_link",) or n.startswith("right_hip"): return "R"
        b = m.body_parentid[b]
    return None
now = [0.0]
pairs_log = []
from surena_sim import leg_clearance
oc = leg_clearance.LegClearance.closest_pairs
def cpairs(self, data, v, side):
    r = oc(self, data, v, side)
    pairs_log.append((now[0], [(p.distance_m, p.rate_mps, p.drift_mps2) for p in r]))
    return r
leg_clearance.LegClearance.closest_pairs = cpairs
def step(self, *a, **k):
    now[0] = self.data.time
    s = orig(self, *a, **k)
    m, d = self.model, self.data
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
        s1, s2 = leg_side(m, b1), leg_side(m, b2)
        if s1 and s2 and s1 != s2:
            mujoco.mj_contactForce(m, d, i, f6)
            log.append((d.time, mujoco.mj_id2name(m, 1, b1), mujoco.mj_id2name(m, 1, b2), c.dist, abs(f6[0])))
    return s
cls.step = step
base = load_scenario(scen, rest)
st = sweep.StressSettings(controller=base.controller.name)
sc = sweep.stress_scenario(base, st, angle, st.durations_s[0], force)
r = runner.run(sc, out_dir=out, progress=False)
print(r.recovered, r.summary.get("failure"))
import os
t0, t1 = float(os.environ.get("T0", 1.8)), float(os.environ.get("T1", 1.95))
for t, ps in pairs_log:
    if t0 <= t <= t1:
        print(f"P {t:.3f} " + " | ".join(f"{d*1000:5.1f}mm {r:+.3f} {dr:+6.1f}" for d, r, dr in ps))
for t, a, b, dist, f in log:
    print(f"{t:.3f} {a} {b} {dist*1000:.1f}mm {f:.0f}N")
