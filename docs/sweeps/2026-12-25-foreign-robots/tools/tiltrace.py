"""tiltrace.py TOML T0 T1 [k=v...]: per tick the torques at their limits, the soles' tilt and yaw (the yaw added in the twenty-ninth session) and the planned per-foot normal force."""
import sys

import numpy as np
from closed_loop import build
from surena_sim.runner import simulate
import mujoco
from surena_sim import wholebody
toml, t0, t1 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
sc, ctrl, plant = build(toml, sys.argv[4:])
m, d = plant.model, plant.data
names = [m.joint(m.actuator_trnid[a, 0]).name for a in range(m.nu)]
desc = plant.robot_description
sole = {s: m.site(desc.leg(s).sole_site).id for s in ("left", "right")}
orig = wholebody.WholeBodyLayer.step
n = [0]
def step(self, *a, **k):
    out = orig(self, *a, **k)
    n[0] += 1
    if t0 <= d.time <= t1 and n[0] % 3 == 0:
        tau = out.tau
        lo, hi = self.builder.torque_lower, self.builder.torque_upper
        sat = [names[i].replace("_joint", "") + f"={tau[plant._act_index[i]]:.0f}" for i in range(m.nu)
               if min(tau[plant._act_index[i]] - lo[plant._act_index[i]], hi[plant._act_index[i]] - tau[plant._act_index[i]]) < 1e-6]
        f = out.forces_in_world
        half = len(f) // 2
        tilt = {s: float(np.arccos(np.clip(d.site_xmat[sole[s]][8], -1, 1))) for s in sole}
        yaw = {s: float(np.arctan2(d.site_xmat[sole[s]][3], d.site_xmat[sole[s]][0])) for s in sole}
        print(f"{d.time:.3f} fz L/R plan {f[:half, 2].sum():6.1f} {f[half:, 2].sum():6.1f} tilt L/R {tilt['left']:.3f} {tilt['right']:.3f} yaw L/R {yaw['left']:+.3f} {yaw['right']:+.3f} fb={out.fallback} sat: {' '.join(sat)}", flush=True)
    return out
wholebody.WholeBodyLayer.step = step
rec = simulate(sc, ctrl, plant)
