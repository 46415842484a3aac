"""massdrift.py SCEN [ANGLE FORCE] [k=v ...]: max |estimate model mass / built - 1| seen by cp_mpc, its model updates, verdict."""
import sys
from surena_controllers.cp_mpc import controller as C
dev = [0.0]; upd = [0]
orig = C.CpMpcController._follow_model_mass
def spy(self, est):
    if est.model_mass_kg is not None:
        dev[0] = max(dev[0], abs(est.model_mass_kg / self.built_robot.mass_kg - 1))
    n = self.n_model_updates
    orig(self, est)
    upd[0] += self.n_model_updates - n
C.CpMpcController._follow_model_mass = spy
from surena_sim import runner
from surena_sim.scenario import load_scenario
from surena_sim.stress import sweep
args = sys.argv[2:]
if args and args[0][0].isdigit():
    angle, force, args = float(args[0]), float(args[1]), args[2:]
    base = load_scenario(sys.argv[1], args)
    st = sweep.StressSettings(controller=base.controller.name)
    sc = sweep.stress_scenario(base, st, angle, st.durations_s[0], force)
else:
    sc = load_scenario(sys.argv[1], args)
import os
out = os.environ.get("OUT")
r = runner.run(sc, out_dir=out, write_outputs=bool(out), progress=False)
print(sys.argv[1:], "recovered", r.recovered, r.summary.get("failure"), "max dev %.5f" % dev[0], "updates", upd[0])
