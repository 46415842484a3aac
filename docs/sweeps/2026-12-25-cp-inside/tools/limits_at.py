"""limits_at.py TOML T [overrides]: joints within 0.15 rad of their range at time T."""
import sys
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "2026-12-25-foreign-robots" / "tools"))
import numpy as np
import mujoco
from closed_loop import build
from surena_sim.runner import simulate
toml, T = sys.argv[1], float(sys.argv[2])
sc, ctrl, plant = build(toml, sys.argv[3:] + [f"duration={T}", "sim.allow_short=true"])
simulate(sc, ctrl, plant)
m, d = plant.model, plant.data
for j in range(m.njnt):
    if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE or not m.jnt_limited[j]:
        continue
    q = d.qpos[m.jnt_qposadr[j]]
    lo, hi = m.jnt_range[j]
    if min(q - lo, hi - q) < 0.15:
        print(f"{m.joint(j).name:28s} q {q:7.3f} range [{lo:6.3f}, {hi:6.3f}]  qfrc_act {d.qfrc_actuator[m.jnt_dofadr[j]]:8.2f}")
