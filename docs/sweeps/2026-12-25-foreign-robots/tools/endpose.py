"""endpose.py TOML [k=v ...]: run the scenario, print every hinge at the end against its range (and its torque)."""
import sys
import numpy as np
from surena_sim.runner import resolve_scenario, simulate
from surena_sim.controller import build_controller
from surena_sim.support import controller_support_inset
from surena_sim.plants import make_plant, robot_params_for
toml = sys.argv[1]
ov = [a for a in sys.argv[2:]]
sc = resolve_scenario(toml, None, ov, None)
robot = robot_params_for(sc)
ctrl = build_controller(sc.controller.name, sc.controller.params, robot)
plant = make_plant(sc, robot=robot, support_inset=controller_support_inset(ctrl))
rec = simulate(sc, ctrl, plant)
m, d = plant.model, plant.data
import mujoco
for j in range(m.njnt):
    if m.jnt_type[j] != 3: continue
    a = m.jnt_qposadr[j]; lo, hi = m.jnt_range[j]
    q = d.qpos[a]
    near = " <== LIMIT" if min(q - lo, hi - q) < 0.03 else ""
    print(f"{m.joint(j).name:28s} q={q:7.3f} [{lo:6.2f},{hi:6.2f}] tau={d.qfrc_actuator[m.jnt_dofadr[j]]:8.2f}{near}")

