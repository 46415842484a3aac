"""stall.py (from the repository root): the x-axis plan from a 0.11 rad lean at rest on the rock, per cp_mpc
parameter set (theta and the CP per third knot)."""
import numpy as np, sys
from surena_controllers.cp_mpc import CpMpcController
from surena_sim.state import RobotParams
sys.path.insert(0, "tests")
from test_mpc_controller import estimate, ROCK
ROBOT = RobotParams.table_i()
x0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.11])
for params in [{}, {"w_flywheel_angle_point": [3e6, 1e6]}, {"w_cp": [1e4, 1e4]}, {"w_flywheel_momentum_point": [3, 1]}, {"w_torque_rate": [1e-3, 1e-3]}, {"w_cop": [0, 0]}, {"horizon": 3.0}]:
    ctl = CpMpcController(params, ROBOT)
    ctl.reset(estimate(support=ROCK))
    ax = ctl.axes[0]
    r = ax.workspace.solve(ax.qp.build(x0, 0.0, (0.0, 0.0), torque_Nm=190.0, angle_rad=(1.4, 1.4)))
    pl = ax.qp.unscale(r.z, x0)
    print(f"{str(params):45s} theta", np.round(pl.states[::3, -1], 3), "xi mm", np.round(1000*pl.states[::3, 1], 1))
print(ctl.steps_s)
print(CpMpcController({}, ROBOT).params.torque_rate_weights(ROBOT))
