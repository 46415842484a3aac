"""screen2.py SCEN 'ANGLE:F1,F2;...' 'cfgA k=v wbc.k=v TRUEPARAMS ym.yaw=0.2' ...: verdict grid (2 procs).

``../../2026-12-24-yaw-weight/tools/screen.py`` with two more switches: ``TRUEPARAMS`` gives the controller the
simulated robot's own reduced model (as the bound has), ``ym.SUB=X`` keeps the joints whose name contains SUB
X rad further inside their ranges in the whole-body layer's joint-limit rows.
"""
import importlib.util
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

_spec = importlib.util.spec_from_file_location(
    "screen", Path(__file__).resolve().parents[2] / "2026-12-24-yaw-weight" / "tools" / "screen.py"
)
screen = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(screen)


def one(args):
    scen, angle, force, ov = args
    if "TRUEPARAMS" in ov:
        import surena_sim.plants as plants

        believed = plants.robot_params_for
        plants.robot_params_for = lambda sc, believed_=True: believed(sc, believed=False)
    ym = {k[3:].split("=")[0]: float(k.split("=")[1]) for k in ov if k.startswith("ym.")}
    if ym:
        import numpy as np

        from surena_sim import wholebody

        init = wholebody.WholeBodyLayer.__init__

        def narrowed(self, *a, **kw):
            init(self, *a, **kw)
            b, m = self.builder, self.terms.model
            for i, name in enumerate(m.names[j] for j in range(2, m.njoints)):
                for sub, extra in ym.items():
                    if sub in name:
                        b.q_lower[i] += extra
                        b.q_upper[i] -= extra
            b._q_limits = np.array([b.q_lower, b.q_upper])

        wholebody.WholeBodyLayer.__init__ = narrowed
    ov = [k for k in ov if k != "TRUEPARAMS" and not k.startswith("ym.")]
    return screen.one((scen, angle, force, ov))


def main(run_one=one, argv=None):
    """Run the grid of ``argv`` (``sys.argv``) with ``run_one`` per job; print one line per configuration."""
    argv = sys.argv if argv is None else argv
    scen = argv[1]
    pts = [(float(a), float(f)) for part in argv[2].split(";") for a, fs in [part.split(":")] for f in fs.split(",")]
    cfgs = [c.split() for c in argv[3:]]
    jobs = [(scen, a, f, c[1:]) for c in cfgs for a, f in pts]
    with ProcessPoolExecutor(2, max_tasks_per_child=1) as ex:
        res = list(ex.map(run_one, jobs))
    for k, c in enumerate(cfgs):
        part = res[k * len(pts) : (k + 1) * len(pts)]
        cells = [f"{a:g}/{f:g}:{'OK' if r[0] else 'x ' + r[1][:22]}" for (a, f), r in zip(pts, part, strict=True)]
        print(f"{c[0]:>14} {sum(r[0] for r in part)}/{len(pts)}  " + "  ".join(cells), flush=True)


if __name__ == "__main__":
    main()
