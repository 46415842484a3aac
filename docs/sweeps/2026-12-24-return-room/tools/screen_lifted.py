"""screen_lifted.py SCEN 'A:F,F;A:F' [lifted|base]...: verdicts with the lifted leg's hip links in the clearance pairs."""
import sys
from concurrent.futures import ProcessPoolExecutor
def one(args):
    scen, angle, force, cfg = args
    if cfg in ("lifted", "lifted_nohiphip"):
        import numpy as np
        from surena_sim import leg_clearance
        orig = leg_clearance.LegClearance.__init__
        def init(self, model, capsules, *a, **kw):
            if kw.get("geom_model") is not None:
                kw["lifted_min_depth"] = 0
            orig(self, model, capsules, *a, **kw)
            if cfg == "lifted_nohiphip" and kw.get("geom_model") is not None:
                for swing, stance in (("left", "right"), ("right", "left")):
                    ii, jj = self._pairs[swing]
                    dl = np.array([c.depth for c in capsules[swing]])
                    ds = np.array([c.depth for c in capsules[stance]])
                    keep = (dl[ii] >= leg_clearance.HIP_LINKS) | (ds[jj] >= leg_clearance.HIP_LINKS)
                    self._pairs[swing] = (ii[keep], jj[keep])
        leg_clearance.LegClearance.__init__ = init
    from surena_sim.scenario import load_scenario
    from surena_sim.stress import sweep
    base = load_scenario(scen, [])
    st = sweep.StressSettings(controller=base.controller.name)
    s = sweep.stress_scenario(base, st, angle, st.durations_s[0], force)
    out = sweep.evaluate_run(sweep.RunTask(s, base.controller.name, angle, st.durations_s[0], force))
    return out.recovered, (out.failure or "")[:40]
if __name__ == "__main__":
    scen = sys.argv[1]
    pts = [(float(a), float(f)) for part in sys.argv[2].split(";") for a, fs in [part.split(":")] for f in fs.split(",")]
    cfgs = sys.argv[3:]
    jobs = [(scen, a, f, c) for c in cfgs for a, f in pts]
    with ProcessPoolExecutor(2, max_tasks_per_child=1) as ex:
        res = list(ex.map(one, jobs))
    for ci, c in enumerate(cfgs):
        print(c, " | ".join(f"{a:g}/{f:g}:{'OK' if r[0] else 'x ' + r[1][:26]}" for (a, f), r in zip(pts, res[ci * len(pts):(ci + 1) * len(pts)])), flush=True)
