"""g1screen.py CFG ANGLE:IMPULSE,... [k=v ...] (k=v: --set strings, or wbc.NAME=V gains): the G1 on the floor, 0.1 s pushes at the CoM (impulse in N s), one run each.

CFG: ``own`` (the checkout's keyframe rule as it is), ``knee=K`` (``STAND_MIN_KNEE_RAD = K``: the model's own
``stand`` with its knees bent to K rad) or ``frac=F`` (``STAND_COM_FRACTION = F``, for a checkout whose rule bends
a straight own ``stand`` until the CoM is at F of its height). Run with PYTHONPATH=CHECKOUT:CHECKOUT/.pp.
"""
import math, sys
from concurrent.futures import ProcessPoolExecutor

def one(args):
    cfg, angle, imp, ov = args
    if cfg.startswith("knee="):
        from surena_sim.robots import adapt
        adapt.STAND_MIN_KNEE_RAD = float(cfg[5:])
    if cfg.startswith("frac="):
        from surena_sim.robots import adapt
        adapt.STAND_COM_FRACTION = float(cfg[5:])
    from closed_loop import replace_gains
    from surena_sim.runner import run

    ov = replace_gains(ov)
    f = imp / 0.1
    a = math.radians(angle)
    push = f"push=[{{start=1.0, duration=0.1, force=[{f * math.cos(a)}, {f * math.sin(a)}, 0.0]}}]"
    r = run("quiet-stance", overrides=["robot.name=unitree_g1", push, "duration=6.1", *ov], write_outputs=False,
            stop_on_failure=True)
    s = r.summary
    return r.recovered, (s.get("failure") or "")[:50], s.get("max_torso_tilt_rad")

if __name__ == "__main__":
    cfg = sys.argv[1]
    pts = [(float(p.split(":")[0]), float(i)) for p in sys.argv[2].split(";") for i in p.split(":")[1].split(",")]
    jobs = [(cfg, a, i, sys.argv[3:]) for a, i in pts]
    with ProcessPoolExecutor(2, max_tasks_per_child=1) as ex:
        res = list(ex.map(one, jobs))
    print(cfg, "  ".join(f"{a:g}/{i:g}:{'OK' if r[0] else 'x ' + r[1][:30]}" for (a, i), r in zip(pts, res)), flush=True)
