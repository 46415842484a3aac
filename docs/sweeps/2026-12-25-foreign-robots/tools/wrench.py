"""wrench.py TOML T0 T1 [k=v...]: desired centroidal wrench (the layer's targets) against the QP's planned one."""
import sys

import numpy as np
from closed_loop import build
from surena_sim.runner import simulate
from surena_sim import wholebody
toml, t0, t1 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
sc, ctrl, plant = build(toml, sys.argv[4:])
d = plant.data
orig = wholebody.WholeBodyLayer.step
n = [0]
def step(self, q, v, contacts, command, H, swing):
    out = orig(self, q, v, contacts, command, H, swing)
    n[0] += 1
    if t0 <= d.time <= t1 and n[0] % 50 == 0:
        b = self.builder
        lay = b.layout(contacts, swing)
        w = np.asarray(b._wrench_weight_gradient_xyz)
        tg = b._target / np.where(w == 0, 1, w)
        f = out.forces_in_world.ravel() / self.gains.force_scale
        planned = (lay.WT.T @ f) * self.gains.force_scale if lay.WT.shape[0] == f.size else lay.WT @ f * self.gains.force_scale
        print(f"{d.time:.3f} desired f {tg[0]:7.2f} {tg[1]:7.2f} {tg[2]:7.1f} M {tg[3]:6.2f} {tg[4]:6.2f} {tg[5]:6.2f} | planned f {planned[0]:7.2f} {planned[1]:7.2f} {planned[2]:7.1f} M {planned[3]:6.2f} {planned[4]:6.2f} {planned[5]:6.2f} | H {H[0]:.3f} {H[1]:.3f}", flush=True)
    return out
wholebody.WholeBodyLayer.step = step
rec = simulate(sc, ctrl, plant)
