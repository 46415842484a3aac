"""plandump.py TOML T1,T2,.. [overrides]: the x axis's MPC plan (knot times, xi, p, tau, H, theta) at those times."""
import sys
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "2026-12-25-foreign-robots" / "tools"))
import numpy as np
from closed_loop import build
from surena_sim.runner import simulate

toml, times = sys.argv[1], [float(t) for t in sys.argv[2].split(",")]
axis = 0
ov = sys.argv[3:]
if ov and ov[0].startswith("axis="):
    axis = int(ov[0][5:]); ov = ov[1:]
sc, ctrl, plant = build(toml, ov)
orig = ctrl._solve
todo = list(times)
def solve(estimate, force, t):
    d = orig(estimate, force, t)
    if todo and t >= todo[0]:
        todo.pop(0)
        ax = ctrl.axes[axis]
        x0 = ctrl._axis_state(estimate, axis, force)
        lo, hi = ctrl.usable_support(estimate.support).bounds()
        print(f"t={t:.3f} x0 c {x0[0]:.4f} xi {x0[1]:.4f} p {x0[2]:.4f} tau {x0[3]:.3f} F {x0[4]:.1f} H {x0[5]:.3f} th {x0[6]:.3f}  cop bounds {lo[axis]:.4f} {hi[axis]:.4f} ref {estimate.support.center_in_world[axis]:.4f}")
        kt = ctrl.knot_times_s[1:]
        S = ax.plan.states
        for k in range(0, len(kt), max(1, len(kt)//14)):
            print(f"   {kt[k]:6.3f}  xi {S[k,1]:.4f} p {S[k,2]:.4f} tau {S[k,3]:7.3f} H {S[k,5]:7.3f} th {S[k,6]:.3f}")
        k = len(kt)-1
        print(f"   {kt[k]:6.3f}  xi {S[k,1]:.4f} p {S[k,2]:.4f} tau {S[k,3]:7.3f} H {S[k,5]:7.3f} th {S[k,6]:.3f}  slack {ax.plan.terminal_slack}")
    return d
ctrl._solve = solve
plant.sim_duration = None
simulate(sc, ctrl, plant)
