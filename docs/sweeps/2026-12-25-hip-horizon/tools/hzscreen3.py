"""hzscreen3.py SPEC DURATION BODY 'ANGLE:IMPULSE,..' [overrides]: the G1 on the floor, one push per point (impulse
in N s over DURATION s, at the CoM for BODY ``com``, at the torso's centre of mass for ``torso``), one run each;
SPEC 'SUB1,SUB2=T' sets the joint-limit horizon T [s] of the joints whose name holds a substring (``none=0``:
nothing changed). Run with PYTHONPATH=CHECKOUT:CHECKOUT/.pp."""
import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor

TORSO_POINT = "[0.00203, 0.00034, 0.18457]"  # the torso's centre of mass in its frame (the README's peer table)


def patch():
    import numpy as np
    from surena_sim import wholebody

    subs, T = os.environ["HZ"].split("=")
    if subs == "none":
        return
    init = wholebody.WholeBodyLayer.__init__

    def rep(self, model, *a, **kw):
        init(self, model, *a, **kw)
        h = self.builder.limit_horizon_s
        for j in range(2, model.njoints):
            if any(s in model.names[j] for s in subs.split(",")):
                h[model.joints[j].idx_v - 6] = float(T)
        self.builder.limit_horizon_s = h

    wholebody.WholeBodyLayer.__init__ = rep


def one(job):
    angle, imp, dur, body, ov = job
    patch()
    from surena_sim.runner import run

    f, a = imp / dur, math.radians(angle)
    where = "" if body == "com" else f', body="{body}", point={TORSO_POINT}'
    push = f"push=[{{start=1.0, duration={dur}, force=[{f * math.cos(a)}, {f * math.sin(a)}, 0.0]{where}}}]"
    r = run("quiet-stance", overrides=["robot.name=unitree_g1", push, f"duration={1.0 + dur + 5.0}", *ov],
            write_outputs=False, stop_on_failure=True)
    return r.recovered, (r.summary.get("failure") or "")[:40]


if __name__ == "__main__":
    os.environ["HZ"] = sys.argv[1]
    dur, body = float(sys.argv[2]), sys.argv[3]
    pts = [(float(p.split(":")[0]), float(i)) for p in sys.argv[4].split(";") for i in p.split(":")[1].split(",")]
    with ProcessPoolExecutor(2, max_tasks_per_child=1) as ex:
        res = list(ex.map(one, [(a, i, dur, body, sys.argv[5:]) for a, i in pts]))
    print(sys.argv[1], dur, body, "  ".join(f"{a:g}/{i:g}:{'OK' if r[0] else 'x ' + r[1]}" for (a, i), r in zip(pts, res)), flush=True)
