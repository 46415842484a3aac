"""armtrace.py TOML JOINTSUBSTR,... [k=v ...]: joint q every 0.05 s."""
import sys
import numpy as np
from surena_sim.runner import resolve_scenario, simulate
from surena_sim.controller import build_controller
from surena_sim.support import controller_support_inset
from surena_sim.plants import make_plant, robot_params_for
toml = sys.argv[1]; subs = sys.argv[2].split(",")
wbc = {k[4:].split('=')[0]: float(k.split('=')[1]) for k in sys.argv[3:] if k.startswith('wbc.')}
ov = [a for a in sys.argv[3:] if not a.startswith('wbc.')]
if wbc:
    import dataclasses
    from surena_sim import wholebody
    orig = wholebody.WholeBodyLayer.__init__
    def init(self, *a, gains=None, **kw):
        gains = dataclasses.replace(gains or wholebody.WholeBodyGains(), **wbc)
        orig(self, *a, gains=gains, **kw)
    wholebody.WholeBodyLayer.__init__ = init
sc = resolve_scenario(toml, None, ov, None)
robot = robot_params_for(sc)
ctrl = build_controller(sc.controller.name, sc.controller.params, robot)
plant = make_plant(sc, robot=robot, support_inset=controller_support_inset(ctrl))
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
