"""decomp.py TOML T [k=v...]: at time T, each cost block's gradient at the QP solution, projected on the
equality constraints' null space: which tasks pull against each other."""
import sys

import numpy as np
import scipy.linalg as sla
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[2] / "2026-12-25-foreign-robots" / "tools"))
from closed_loop import build
from surena_sim import wholebody
from surena_sim.runner import simulate

toml, T = sys.argv[1], float(sys.argv[2])
sc, ctrl, plant = build(toml, sys.argv[3:])
d = plant.data
orig = wholebody.WholeBodyLayer.step
done = [False]


def step(self, q, v, contacts, command, am, swing):
    out = orig(self, q, v, contacts, command, am, swing)
    if d.time >= T and not done[0]:
        done[0] = True
        b = self.builder
        lay = b.layout(contacts, swing)
        P = self.last_problem
        x = self.workspace.solver.results.x.copy() if hasattr(self.workspace, "solver") else None
        nv = self.nv
        # recompute the solution from output
        qdd = out.qdd
        f = out.forces_in_world.reshape(-1) / self.gains.force_scale
        x = np.concatenate([qdd, f])
        grads = {}
        # acceleration tasks, per block
        names = []
        if lay.with_swing_task:
            names += ["swing"] * 6
        for c in contacts:
            if c.kind != "area":
                names += ["stance_rot"] * (1 if c.kind == "line" else 3)
        names += ["torso_tilt", "torso_tilt", "torso_yaw"]
        if lay.with_flywheel:
            names += ["flywheel", "flywheel"]
        for r, nm in enumerate(names):
            gr = np.zeros_like(x)
            gr[:nv] = lay.wt[r] * lay.Jt[r] * (lay.Jt[r] @ qdd + lay.bt[r])
            grads[nm] = grads.get(nm, 0) + gr
        # posture diagonal and qdd reg
        gp = np.zeros_like(x)
        diag = b._qdd_diagonal
        q_err = self.targets.posture[7:] - q[7:]
        gp[:nv] = diag * qdd
        gp[6:nv] -= b._posture_kp_w * q_err - b._posture_kd_w * v[6:]
        grads["posture+reg"] = gp
        gw = np.zeros_like(x)
        gw[nv:] = P.H[nv:, nv:] @ f + P.g[nv:]
        grads["wrench"] = gw
        total = P.H @ x + P.g
        # the remainder (lean posture etc.)
        grads["other"] = total - sum(grads.values())
        N = sla.null_space(P.A)
        print("eq residual", np.abs(P.A @ x - P.b).max(), "null dim", N.shape[1])
        pg = {k: N.T @ g for k, g in grads.items()}
        tot = N.T @ total
        print(f"|N^T grad total| {np.linalg.norm(tot):.3e}")
        for k, g in pg.items():
            print(f"{k:12s} |proj| {np.linalg.norm(g):.3e}  " + " ".join(
                f"{k2[:6]}:{(g @ g2) / (np.linalg.norm(g) * np.linalg.norm(g2) + 1e-30):+.2f}" for k2, g2 in pg.items()))
        # active inequalities
        Cx = P.C @ x
        act = np.where((Cx - P.l < 1e-6) | (P.u - Cx < 1e-6))[0]
        print("active ineq rows", act.tolist())
        # wrench residual
        com = self.terms.data.com[0]
        wt = lay.WT.T @ (f * self.gains.force_scale)
        wdes = self.builder._target / np.array(self.builder._wrench_weight_gradient_xyz)
        print("wrench achieved", wt.round(3), "desired", wdes.round(3), "weights", np.array(self.builder._wrench_weight_gradient_xyz))
        def kkt(H, g):
            n = H.shape[0]; m_ = P.A.shape[0]
            K = np.block([[H, P.A.T], [P.A, np.zeros((m_, m_))]])
            sol = np.linalg.lstsq(K, np.concatenate([-g, P.b]), rcond=None)[0]
            return sol[:n]
        rows_fw = [r for r, nm in enumerate(names) if nm == "flywheel"]
        Hf = np.zeros_like(P.H); gf = np.zeros_like(P.g)
        for r in rows_fw:
            Hf[:nv, :nv] += lay.wt[r] * np.outer(lay.Jt[r], lay.Jt[r]); gf[:nv] += lay.wt[r] * lay.Jt[r] * lay.bt[r]
        # posture pieces: diagonal weights on qdd and linear term
        pw = b._qdd_diagonal.copy(); pw[:6] = 0; pw[6:] -= self.gains.w_qdd_reg
        names_j = [self.terms.model.names[j] for j in range(2, self.terms.model.njoints)]
        legs = np.array([any(k in n for k in ("hip", "knee", "ankle")) for n in names_j])
        def post(mask):
            Hp = np.zeros_like(P.H); gp = np.zeros_like(P.g)
            idx = 6 + np.where(mask)[0]
            Hp[idx, idx] = pw[idx]
            gp[idx] = -(b._posture_kp_w[idx - 6] * q_err[idx - 6] - b._posture_kd_w[idx - 6] * v[idx])
            return Hp, gp
        Hl, gl = post(legs); Hu, gu = post(~legs)
        print("leg posture errors", {n: round(float(e), 3) for n, e, l in zip(names_j, q_err, legs) if l and abs(e) > 0.01})
        print("upper posture errors", {n: round(float(e), 3) for n, e, l in zip(names_j, q_err, legs) if (not l) and abs(e) > 0.01})
        for label, (H2, g2) in {"nofw nolegpost": (P.H - Hf - Hl, P.g - gf - gl), "nofw noupperpost": (P.H - Hf - Hu, P.g - gf - gu), "nolegpost": (P.H - Hl, P.g - gl),"full": (P.H, P.g), "no flywheel task": (P.H - Hf, P.g - gf), "flywheel x10": (P.H + 9 * Hf, P.g + 9 * gf)}.items():
            x2 = kkt(H2, g2)
            f2 = x2[nv:] * self.gains.force_scale
            w2 = lay.WT.T @ f2
            alpha = lay.Jt[rows_fw[1]] @ x2[:nv]
            print(f"{label:18s} torso alpha_y {alpha:+.4f} wrench fx {w2[0]:+.3f} fz {w2[2]:.2f} Hdot_y {w2[4]:+.4f}")
        print("planned Hdot", self.builder._target[3:] / np.array(self.builder._wrench_weight_gradient_xyz[3:]))
        print("task rows target vs achieved:")
        for r, nm in enumerate(names):
            print(f"  {nm} target {-lay.bt[r]:+.4f} achieved {lay.Jt[r] @ qdd:+.4f} w {lay.wt[r]:.3g}")
    return out


wholebody.WholeBodyLayer.step = step
sc = sc._replace(duration_s=T + 0.01) if hasattr(sc, "_replace") else sc
simulate(sc, ctrl, plant)
