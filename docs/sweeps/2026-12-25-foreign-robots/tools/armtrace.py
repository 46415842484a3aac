"""armtrace.py TOML JOINTSUBSTR,... [k=v ...]: joint q every 0.05 s."""
import sys

import numpy as np
from closed_loop import build
from surena_sim.runner import simulate
toml = sys.argv[1]; subs = sys.argv[2].split(",")
sc, ctrl, plant = build(toml, sys.argv[3:])
m, d = plant.model, plant.data
js = [j for j in range(m.njnt) if m.jnt_type[j] == 3 and any(s in m.joint(j).name for s in subs)]
print("t     " + " ".join(f"{m.joint(j).name[:12]:>12s}" for j in js))
step = plant.step
n = [0]
def wrapped(*a, **k):
    r = step(*a, **k)
    n[0] += 1
    if n[0] % 50 == 0 and (0.9 < d.time < 2.5 or n[0] % 500 == 0):
        print(f"{d.time:5.2f} " + " ".join(f"{d.qpos[m.jnt_qposadr[j]]:12.3f}" for j in js), flush=True)
    return r
plant.step = wrapped
rec = simulate(sc, ctrl, plant)
print(rec.table.shape, "done")
