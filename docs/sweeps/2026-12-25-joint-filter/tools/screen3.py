"""screen3.py SCEN 'ANGLE:F1,F2;...' 'cfg k=v ...' ...: ``../../2026-12-24-model-mass/tools/screen2.py`` (one run
per point and configuration, 2 processes) with two more families of switches:

- ``ki.NAME=V``: a keyword of ``KinematicInertialEstimator`` (``ki.joint_innovation_gate=4``,
  ``ki.joint_accel_std=30``);
- ``lc.brake_above=V``: the leg-clearance rows of a pair closing faster than V m/s also ask for the
  stopping deceleration ``d'^2 / (2 (d - d_min))`` (gap floored at 1 mm; V = 0: every closing pair);
  ``lc.act=V`` / ``lc.acc=V``: the rows' activation distance [m] / acceleration cap [m/s^2].
"""
import importlib.util
from pathlib import Path

_spec = importlib.util.spec_from_file_location(
    "screen2", Path(__file__).resolve().parents[2] / "2026-12-24-model-mass" / "tools" / "screen2.py"
)
screen2 = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(screen2)

def one(args):
    scen, angle, force, ov = args
    ki = {k[3:].split("=")[0]: float(k.split("=")[1]) for k in ov if k.startswith("ki.")}
    ov = [k for k in ov if not k.startswith("ki.")]
    if ki:
        from surena_sim.estimation import kinematic_inertial as K
        cls = [v for v in vars(K).values() if isinstance(v, type) and hasattr(v, "set_joint_acceleration_input")][0]
        kinit = cls.__init__
        def kpatched(self, *a, **kw):
            kw.update(ki)
            kinit(self, *a, **kw)
        cls.__init__ = kpatched
    lc = {k[3:].split("=")[0]: float(k.split("=")[1]) for k in ov if k.startswith("lc.")}
    ov = [k for k in ov if not k.startswith("lc.")]
    if lc:
        from surena_sim import leg_clearance as L
        if "brake_above" in lc:
            above = lc["brake_above"]

            def bound(d, dmin, rate, drift, T, amax):
                demand = 2.0 / (T * T) * (dmin - d - rate * T)
                if -rate > above:
                    gap = max(d - dmin, 1e-3)
                    demand = max(demand, rate * rate / (2.0 * gap))
                return min(demand, amax) - drift
            L.distance_lower_bound = bound
        init = L.LegClearance.__init__
        def linit(self, *a, **kw):
            init(self, *a, **kw)
            if "act" in lc:
                self.activation_m = lc["act"]
            if "acc" in lc:
                self.acc_max = lc["acc"]
        L.LegClearance.__init__ = linit
    return screen2.one((scen, angle, force, ov))

if __name__ == "__main__":
    screen2.main(run_one=one)
