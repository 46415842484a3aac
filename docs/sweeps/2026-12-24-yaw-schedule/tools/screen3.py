"""screen3.py SCEN 'ANGLE:F1,F2;...' 'cfgA k=v wbc.k=v tw.SUB=W tw0=T0 tw1=T1' ...: verdict grid (2 procs).

``../../2026-12-24-model-mass/tools/screen2.py`` with one more switch: ``tw.SUB=W`` adds a posture weight on
the joints whose name contains SUB that grows with the torso's tilt from upright: ``W * clip((tilt - T0) /
(T1 - T0), 0, 1)`` (``tw0`` / ``tw1``, default 0.7 / 1.2 rad), so that the yaw hinges stop lending tilt once
the torso is far over (at 1.2 rad of lean the waist yaw axis is nearly horizontal).

The screens in this folder ran it on 8cd68bf, where ``WholeBodyGains.w_posture_vertical_lean`` (the same
weight, built in) was still 0; on the code that adopted 1.0 the switch adds to it (``wbc.
w_posture_vertical_lean=0`` through ``screen2.py``'s parent screen drops the built-in one).
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "2026-12-24-model-mass" / "tools"))
import screen2  # noqa: E402


def one(args):
    scen, angle, force, ov = args
    tw = {k[3:].split("=")[0]: float(k.split("=")[1]) for k in ov if k.startswith("tw.")}
    t0 = float(next((k.split("=")[1] for k in ov if k.startswith("tw0=")), 0.7))
    t1 = float(next((k.split("=")[1] for k in ov if k.startswith("tw1=")), 1.2))
    if tw:
        import numpy as np

        from surena_sim import wholebody

        init = wholebody.WholeBodyLayer.__init__

        def patched(self, *a, **kw):
            init(self, *a, **kw)
            b, m = self.builder, self.terms.model
            names = [m.names[j] for j in range(2, m.njoints)]
            extra = np.zeros(len(names))
            for i, name in enumerate(names):
                for sub, w in tw.items():
                    if sub in name:
                        extra[i] = w
            idx = np.flatnonzero(extra)
            build = b.build

            def build2(terms, v, q, contacts, command, targets, angular_momentum, swing_side):
                problem, tmap = build(terms, v, q, contacts, command, targets, angular_momentum, swing_side)
                tilt = float(np.arccos(np.clip(terms.frame_rotation["torso"][2, 2], -1.0, 1.0)))
                s = min(max((tilt - t0) / (t1 - t0), 0.0), 1.0)
                if s > 0.0:
                    g = b.gains
                    for i in idx:
                        w = extra[i] * s
                        problem.H[6 + i, 6 + i] += w
                        problem.g[6 + i] -= w * (g.posture_kp * (targets.posture[7 + i] - q[7 + i]) - g.posture_kd * v[6 + i])
                return problem, tmap

            b.build = build2

        wholebody.WholeBodyLayer.__init__ = patched
    ov = [k for k in ov if not k.startswith("tw")]
    return screen2.one((scen, angle, force, ov))


if __name__ == "__main__":
    screen2.main(one)
