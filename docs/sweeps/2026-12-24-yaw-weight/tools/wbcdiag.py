"""wbcdiag.py SCEN ANGLE FORCE T0,T1,... [k=v]: joint torques/limits at given times."""
import sys
import numpy as np
from surena_sim import wholebody, runner
from surena_sim.scenario import load_scenario
from surena_sim.stress import sweep
scen, angle, force = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
times = [float(t) for t in sys.argv[4].split(',')]
base = load_scenario(scen, sys.argv[5:])
st = sweep.StressSettings(controller=base.controller.name)
s = sweep.stress_scenario(base, st, angle, st.durations_s[0], force)
orig = wholebody.WholeBodyLayer.step
state = {"n": 0}
def step(self, q, v, contacts, command, H, swing):
    out = orig(self, q, v, contacts, command, H, swing)
    state["n"] += 1
    t = state["n"] * 0.001
    for tt in times:
        if abs(t - tt) < 0.0005:
            m = self.terms.model
            names = [m.names[j] for j in range(2, m.njoints)]
            b = self.builder
            tau = out.tau
            qa = q[7:]
            sat = [f"{n}:{tau[i]:.0f}" for i, n in enumerate(names) if tau[i] <= b.torque_lower[i] + 1 or tau[i] >= b.torque_upper[i] - 1]
            lo, hi = b.q_lower, b.q_upper
            near = [f"{n}:{qa[i]:.2f}[{lo[i]:.2f},{hi[i]:.2f}]" for i, n in enumerate(names) if qa[i] < lo[i] + 0.06 or qa[i] > hi[i] - 0.06]
            big = sorted(((abs(tau[i]), n, tau[i]) for i, n in enumerate(names)), reverse=True)[:6]
            print(f"t={t:.3f} Hdot_ref={np.round(command.flywheel_torque_ref,1)} H={np.round(H,1)} sat={sat}\n   near={near}\n   big={[f'{n}:{x:.0f}' for _, n, x in big]}")
    return out
wholebody.WholeBodyLayer.step = step
r = runner.run(s, write_outputs=False, progress=False)
print(r.recovered, r.summary.get("failure"))
