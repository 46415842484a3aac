"""rh.py: receding-horizon return of the x-axis flywheel from rest at theta0 on the rock (abstract model)."""
import sys, dataclasses
import numpy as np
from surena_sim.scenario import load_scenario
from surena_sim import robot as rb
import surena_controllers.cp_mpc.controller as C
from surena_sim.support import SupportPolygon
import proxsuite

def run(over, theta0=-0.318, T=3.0, axis=0, ANG=(1.3, 1.1)):
    sc = load_scenario("paper-rock", [])
    params = dict(sc.controller.params); params.update(over)
    robot = rb.robot_params()
    ctrl = C.CpMpcController(params, robot)
    ax = ctrl.axes[axis]
    x = np.zeros(7); x[6] = theta0
    kt = ctrl.knot_times_s
    out = []
    t = 0.0
    lim = ctrl._axis_torque[axis]
    while t < T:
        data = ax.qp.build(x, 0.0, (0.0, 0.0), torque_Nm=190.0, angle_rad=ANG, terminal_cop_bounds=(0.0, 0.0))
        res = ax.workspace.solve(data)
        plan = ax.qp.unscale(res.z, x)
        # state at 10 ms: interpolate the knots
        st = np.vstack([x, plan.states])
        x = np.array([np.interp(0.01, kt, st[:, j]) for j in range(7)])
        x[4] = 0.0
        t += 0.01
        out.append((t, x[6], x[1], x[3]))
    out = np.array(out)
    return out

if __name__ == "__main__":
    for name, over in [("default", {}), ("wtr 0.1", {"w_torque_rate": [0.1, 0.1]}), ("wtr 0.01", {"w_torque_rate": [0.01, 0.01]}), ("wang 1e6", {"w_flywheel_angle": [1e6, 1e6]})]:
        o = run(over)
        print(name, " ".join(f"{o[i,1]:.3f}" for i in range(0, len(o), 25)), " max|xi| %.3f" % np.abs(o[:, 2]).max())
    for ang in [(0.13, 0.13), (0.3, 0.3)]:
        o = run({}, ANG=ang)
        print("ang", ang, " ".join(f"{o[i,1]:.3f}" for i in range(0, len(o), 25)))
