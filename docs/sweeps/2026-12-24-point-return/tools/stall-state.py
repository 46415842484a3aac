"""stall-state.py (from the repository root): the x-axis plan from the stalled state of the 202.5 deg / 396.5 N
realistic trace at 5.5 s, as it ran and with the push estimate, momentum and torque zeroed."""
import numpy as np
from surena_controllers.cp_mpc import CpMpcController
from surena_sim.state import RobotParams
from surena_sim.support import SupportPolygon
import sys
sys.path.insert(0, "tests")
from test_mpc_controller import estimate, ROCK
ROBOT = RobotParams.table_i()
ctl = CpMpcController({}, ROBOT)
ctl.reset(estimate(support=ROCK))
ax = ctl.axes[0]
base = np.array([0.0, -0.001, 0.0, 0.334, 6.53, 0.077, 0.110])
for name, x0, ang in [("as run", base, (0.1668, 0.1668)), ("F=0", base * [1,1,1,1,0,1,1], (0.1668, 0.1668)),
                      ("as run, angle 1.4", base, (1.4, 1.4)), ("F=0, angle 1.4", base * [1,1,1,1,0,1,1], (1.4, 1.4)),
                      ("F=0,H=0,tau=0", base * [1,1,1,0,0,0,1], (1.4, 1.4))]:
    r = ax.workspace.solve(ax.qp.build(x0, 0.0, (0.0, 0.0), torque_Nm=190.0, angle_rad=ang))
    pl = ax.qp.unscale(r.z, x0)
    print(f"{name:20s} theta", np.round(pl.states[::3, -1], 3), " tau", np.round(pl.states[::3, 3], 1))
