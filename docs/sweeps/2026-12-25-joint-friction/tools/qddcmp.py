"""qddcmp.py TOML T0 T1 SUBS [k=v...]: planned (QP) vs realised (MuJoCo qacc) joint accelerations."""
import sys

import numpy as np
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[2] / "2026-12-25-foreign-robots" / "tools"))
from closed_loop import build
from surena_sim import wholebody
from surena_sim.runner import simulate

toml, t0, t1, subs = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4].split(",")
sc, ctrl, plant = build(toml, sys.argv[5:])
m, d = plant.model, plant.data
js = [j for j in range(m.njnt) if m.jnt_type[j] == 3 and any(s in m.joint(j).name for s in subs)]
print("joints", [m.joint(j).name for j in js])
orig = wholebody.WholeBodyLayer.step
last = {}
def step(self, *a, **k):
    out = orig(self, *a, **k)
    last["qdd"] = out.qdd.copy(); last["tau"] = out.tau.copy()
    return out
wholebody.WholeBodyLayer.step = step
pstep = plant.step
n = [0]
def pstep2(*a, **k):
    s = pstep(*a, **k)
    n[0] += 1
    if t0 <= d.time <= t1 and n[0] % 4 == 0 and "qdd" in last:
        cells = []
        for j in js:
            dof = m.jnt_dofadr[j]
            cells.append(f"{m.joint(j).name.replace('_joint','')[6:]}: {last['qdd'][dof]:+7.1f}/{d.qacc[dof]:+7.1f} f{d.qfrc_constraint[dof]:+5.1f}")
        print(f"{d.time:.3f} " + " | ".join(cells), flush=True)
    return s
plant.step = pstep2
simulate(sc, ctrl, plant)
