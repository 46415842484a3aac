"""legcon.py SCEN ANGLE FORCE [k=v]: which geoms touch between the legs (not terrain), first times."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "2026-12-24-point-return" / "tools"))
import mujoco
import numpy as np
from surena_sim.plants import mujoco as pm
from stress_run import stress_run
seen = {}
orig = pm.MujocoPlant.step
def step(self, cmd, pushes):
    out = orig(self, cmd, pushes)
    m, d = self.model, self.data
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if c.geom1 in self._terrain_set or c.geom2 in self._terrain_set:
            continue
        n1 = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, c.geom1) or f"g{c.geom1}:{mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[c.geom1])}"
        n2 = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, c.geom2) or f"g{c.geom2}:{mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[c.geom2])}"
        mujoco.mj_contactForce(m, d, i, f6)
        key = (n1, n2)
        if key not in seen:
            seen[key] = []
        if len(seen[key]) < 3 or f6[0] > max(x[1] for x in seen[key]):
            seen[key].append((round(d.time, 3), round(float(f6[0]), 1), round(float(c.dist) * 1000, 1)))
    return out
pm.MujocoPlant.step = step
stress_run(sys.argv[1:])
for k, v in seen.items():
    print(k, v[:3], "max", max(v, key=lambda x: x[1]))
