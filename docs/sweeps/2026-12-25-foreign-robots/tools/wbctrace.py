"""wbctrace.py TOML T0 T1 [k=v...]: the WBC's planned normal force sum and the leg torques vs limits per tick."""
import sys
import numpy as np
from surena_sim.runner import resolve_scenario, simulate
from surena_sim.controller import build_controller
from surena_sim.support import controller_support_inset
from surena_sim.plants import make_plant, robot_params_for
from surena_sim import wholebody
toml, t0, t1 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
sc = resolve_scenario(toml, None, sys.argv[4:], None)
robot = robot_params_for(sc)
ctrl = build_controller(sc.controller.name, sc.controller.params, robot)
plant = make_plant(sc, robot=robot, support_inset=controller_support_inset(ctrl))
m, d = plant.model, plant.data
names = [m.joint(m.actuator_trnid[a, 0]).name for a in range(m.nu)]
legs = [i for i, n in enumerate(names) if any(s in n for s in ("hip_pitch", "knee", "ankle_pitch"))]
orig = wholebody.WholeBodyLayer.step
def step(self, *a, **k):
    out = orig(self, *a, **k)
    if t0 <= d.time <= t1:
        f = out.forces_in_world
        fz = float(np.sum(f[:, 2])) if f is not None else float("nan")
        tau = out.tau if hasattr(out, "tau") else self.last_tau
        lo, hi = self.builder.torque_lower, self.builder.torque_upper
        cells = []
        q, v = a[0], a[1]
        ql = self.builder._q_limits
        T = self.gains.limit_horizon_s
        for jj in range(len(q) - 7):
            pred = q[7 + jj] + v[6 + jj] * T
            room = min(pred - ql[0, jj], ql[1, jj] - pred)
            if room < 0.02:
                cells.append(f"LIM {self.terms.model.names[jj + 2]} q={q[7+jj]:.3f} v={v[6+jj]:.2f} [{ql[0,jj]:.3f},{ql[1,jj]:.3f}]")
        for i in legs[:0]:
            j = plant._act_index[i]
            sat = "*" if min(tau[j] - lo[j], hi[j] - tau[j]) < 1e-6 else " "
            cells.append(f"{names[i][:14]}={tau[j]:7.1f}{sat}")
        mfz = sum(c.normal_force for c in []) if False else None
        w = self.builder._wrench_weight_gradient_xyz
        tg = self.builder._target / np.where(np.asarray(w) == 0, 1, np.asarray(w))
        fx = float(np.sum(f[:, 0]))
        print(f"{d.time:.3f} des f=({tg[0]:6.1f},{tg[2]:6.1f}) ty={tg[4]:6.1f} qp fx={fx:6.1f} fz_qp={fz:7.1f} fb={getattr(out,'fallback',None)} " + " ".join(cells), flush=True)
    return out
wholebody.WholeBodyLayer.step = step
rec = simulate(sc, ctrl, plant)
