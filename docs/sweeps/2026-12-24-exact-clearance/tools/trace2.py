"""trace2.py SCEN ANGLE FORCE OUT [wbc.k=v ...] [k=v ...]: a stress run with whole-body gain overrides, trace.csv,
plus clearance log (t, min distance, active rows) to OUT/clear.csv."""
import sys, dataclasses
import numpy as np
from surena_sim import wholebody, runner
from surena_sim.scenario import load_scenario
from surena_sim.stress import sweep
scen, angle, force, out = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
wbc = {}
rest = []
for k in sys.argv[5:]:
    if k.startswith('wbc.'):
        n, v = k[4:].split('=')
        wbc[n] = int(v) if v.isdigit() else float(v)
    else:
        rest.append(k)
orig = wholebody.WholeBodyLayer.__init__
def init(self, *a, gains=None, **kw):
    gains = dataclasses.replace(gains or wholebody.WholeBodyGains(), **wbc)
    orig(self, *a, gains=gains, **kw)
wholebody.WholeBodyLayer.__init__ = init
log = []
from surena_sim import leg_clearance
oc = leg_clearance.LegClearance.closest_pairs
def cp(self, data, v, side):
    r = oc(self, data, v, side)
    log.append((len(log), self.last_min_distance_m, sum(1 for p in r if p.distance_m < 0.03)))
    return r
leg_clearance.LegClearance.closest_pairs = cp
base = load_scenario(scen, rest)
st = sweep.StressSettings(controller=base.controller.name)
s = sweep.stress_scenario(base, st, angle, st.durations_s[0], force)
r = runner.run(s, out_dir=out, progress=False)
np.savetxt(f"{out}/clear.csv", np.array(log), delimiter=",", header="call,min_d,rows_within_3cm")
print(r.recovered, r.summary.get("failure"))
