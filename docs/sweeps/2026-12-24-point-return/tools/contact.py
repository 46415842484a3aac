"""contact.py SCEN ANGLE FORCE [k=v]: the true contact normal force on the terrain vs the F/T reading, last ticks."""
import sys
import mujoco
import numpy as np
from surena_sim.plants import mujoco as pm
from stress_run import stress_run
log = []
orig = pm.MujocoPlant.step
def step(self, cmd, pushes):
    out = orig(self, cmd, pushes)
    m, d = self.model, self.data
    normal = 0.0
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if c.geom1 in self._terrain_set or c.geom2 in self._terrain_set:
            mujoco.mj_contactForce(m, d, i, f6)
            normal += f6[0]
    log.append((d.time, normal, d.ncon))
    return out
pm.MujocoPlant.step = step
stress_run(sys.argv[1:])
for t, n, k in log[-15:]:
    print(f"t {t:.3f} terrain contact normal {n:8.1f} N, contacts {k}")
