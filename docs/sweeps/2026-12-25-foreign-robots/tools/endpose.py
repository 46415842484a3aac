"""endpose.py TOML [k=v ...]: run the scenario, print every hinge at the end against its range (and its torque)."""
import sys

import numpy as np
from closed_loop import build
from surena_sim.runner import simulate
toml = sys.argv[1]
ov = [a for a in sys.argv[2:]]
sc, ctrl, plant = build(toml, ov)
rec = simulate(sc, ctrl, plant)
m, d = plant.model, plant.data
import mujoco
for j in range(m.njnt):
    if m.jnt_type[j] != 3: continue
    a = m.jnt_qposadr[j]; lo, hi = m.jnt_range[j]
    q = d.qpos[a]
    near = " <== LIMIT" if min(q - lo, hi - q) < 0.03 else ""
    print(f"{m.joint(j).name:28s} q={q:7.3f} [{lo:6.2f},{hi:6.2f}] tau={d.qfrc_actuator[m.jnt_dofadr[j]]:8.2f}{near}")

