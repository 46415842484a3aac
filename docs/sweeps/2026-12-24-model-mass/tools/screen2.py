"""screen.py SCEN 'ANGLE:F1,F2;ANGLE:F..' 'cfgA k=v wbc.k=v TRUEPARAMS' ... : verdict grid (2 procs); TRUEPARAMS gives the controller the simulated robot's own reduced model."""
import sys, json
from concurrent.futures import ProcessPoolExecutor
def one(args):
    scen, angle, force, ov = args
    wbc = {k[4:].split('=')[0]: (int(k.split('=')[1]) if k.split('=')[1].isdigit() else float(k.split('=')[1])) for k in ov if k.startswith('wbc.')}
    jw = {k[3:].split('=')[0]: float(k.split('=')[1]) for k in ov if k.startswith('jw.')}
    ov = [k for k in ov if not k.startswith('wbc.') and not k.startswith('jw.')]
    if jw:
        import numpy as np
        from surena_sim import wholebody
        orig2 = wholebody.WholeBodyLayer.__init__
        def init2(self, *a, **kw):
            orig2(self, *a, **kw)
            b = self.builder
            m = self.terms.model
            names = [m.names[j] for j in range(2, m.njoints)]
            for i, n in enumerate(names):
                for sub, w in jw.items():
                    if sub in n:
                        b._qdd_diagonal[6 + i] += w - b.posture_weight[i]
                        b.posture_weight[i] = w
                        b._posture_kp_w[i] = w * b.gains.posture_kp
                        b._posture_kd_w[i] = w * b.gains.posture_kd
        wholebody.WholeBodyLayer.__init__ = init2
    if 'TRUEPARAMS' in ov:
        ov = [k for k in ov if k != 'TRUEPARAMS']
        import surena_sim.plants as plants
        orig3 = plants.robot_params_for
        plants.robot_params_for = lambda sc, believed=True: orig3(sc, believed=False)
    if wbc:
        import dataclasses
        from surena_sim import wholebody
        orig = wholebody.WholeBodyLayer.__init__
        def init(self, *a, gains=None, **kw):
            gains = dataclasses.replace(gains or wholebody.WholeBodyGains(), **wbc)
            orig(self, *a, gains=gains, **kw)
        wholebody.WholeBodyLayer.__init__ = init
    from surena_sim.scenario import load_scenario
    from surena_sim.stress import sweep
    base = load_scenario(scen, ov)
    st = sweep.StressSettings(controller=base.controller.name)
    s = sweep.stress_scenario(base, st, angle, st.durations_s[0], force)
    out = sweep.evaluate_run(sweep.RunTask(s, base.controller.name, angle, st.durations_s[0], force))
    tilt = out.metrics.get("max_torso_tilt_rad")
    return out.recovered, (out.failure or "")[:40], tilt
if __name__ == '__main__':
    scen = sys.argv[1]
    pts = []
    for part in sys.argv[2].split(';'):
        a, fs = part.split(':')
        pts += [(float(a), float(f)) for f in fs.split(',')]
    cfgs = [c.split() for c in sys.argv[3:]]
    jobs = [(scen, a, f, c[1:]) for c in cfgs for a, f in pts]
    with ProcessPoolExecutor(2, max_tasks_per_child=1) as ex:
        res = list(ex.map(one, jobs))
    i = 0
    for c in cfgs:
        line = []
        for a, f in pts:
            r = res[i]; i += 1
            line.append(f"{a:g}/{f:g}:{'OK' if r[0] else 'x '+r[1][:22]}")
        print(c[0], " | ".join(line), flush=True)
