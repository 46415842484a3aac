"""endtilt.py TOML 'cfg wbc.k=v ...' ...: the torso tilt at the end of the run per configuration (2 processes)."""
import sys
from concurrent.futures import ProcessPoolExecutor
def one(args):
    toml, ov = args
    import dataclasses
    wbc = {k[4:].split('=')[0]: float(k.split('=')[1]) for k in ov if k.startswith('wbc.')}
    ov = [k for k in ov if not k.startswith('wbc.')]
    from surena_sim import wholebody
    if wbc:
        orig = wholebody.WholeBodyLayer.__init__
        def init(self, *a, gains=None, **kw):
            orig(self, *a, gains=dataclasses.replace(gains or wholebody.WholeBodyGains(), **wbc), **kw)
        wholebody.WholeBodyLayer.__init__ = init
    from surena_sim.runner import run, ALL_COLUMNS
    r = run(toml, overrides=ov, write_outputs=False)
    t = r.trace["torso_tilt_rad"]
    return r.recovered, float(t[-1]), float(t[len(t) * 2 // 3])
if __name__ == "__main__":
    toml = sys.argv[1]; cfgs = [c.split() for c in sys.argv[2:]]
    with ProcessPoolExecutor(2, max_tasks_per_child=1) as ex:
        res = list(ex.map(one, [(toml, c[1:]) for c in cfgs]))
    for c, r in zip(cfgs, res):
        print(f"{c[0]:>12} recovered={r[0]} tilt at 2/3 {r[2]:.3f} at the end {r[1]:.3f}", flush=True)
