"""wbctrace.py TOML T0 T1 [k=v...]: per tick from T0 to T1 s, the layer's desired force (x, z) and moment (y)
against its planned force, and every joint whose joint-limit row is within 0.02 rad of binding
(``q + v T`` against the row's range)."""
import sys

import numpy as np
from closed_loop import build
from surena_sim import wholebody
from surena_sim.runner import simulate

toml, t0, t1 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
sc, ctrl, plant = build(toml, sys.argv[4:])
d = plant.data
orig = wholebody.WholeBodyLayer.step


def step(self, *a, **k):
    out = orig(self, *a, **k)
    if t0 <= d.time <= t1:
        f = out.forces_in_world
        q, v = a[0], a[1]
        ql = self.builder._q_limits
        T = self.gains.limit_horizon_s
        cells = []
        for jj in range(len(q) - 7):
            pred = q[7 + jj] + v[6 + jj] * T
            if min(pred - ql[0, jj], ql[1, jj] - pred) < 0.02:
                name = self.terms.model.names[jj + 2]
                cells.append(f"LIM {name} q={q[7 + jj]:.3f} v={v[6 + jj]:.2f} [{ql[0, jj]:.3f},{ql[1, jj]:.3f}]")
        w = np.asarray(self.builder._wrench_weight_gradient_xyz)
        tg = self.builder._target / np.where(w == 0, 1, w)
        print(
            f"{d.time:.3f} des f=({tg[0]:6.1f},{tg[2]:6.1f}) ty={tg[4]:6.1f} qp fx={f[:, 0].sum():6.1f} "
            f"fz_qp={f[:, 2].sum():7.1f} fb={out.fallback} " + " ".join(cells),
            flush=True,
        )
    return out


wholebody.WholeBodyLayer.step = step
simulate(sc, ctrl, plant)
