"""loud.py SCEN ANGLE FORCE [k=v ...]: a stress run that logs the push estimate cp_mpc sees; prints its last
sample above 20 N, its max / mean per 0.25 s window, and when the return weights switched."""
import sys, numpy as np
import surena_controllers.cp_mpc.controller as C
from stress_run import stress_run
log, switches = [], []
orig = C.PushEvent.update
def upd(self, t, f):
    r = orig(self, t, f)
    log.append((t, float(np.hypot(f[0], f[1]))))
    return r
C.PushEvent.update = upd
if hasattr(C.CpMpcController, "_follow_return"):
    orig_ret = C.CpMpcController._follow_return
    def ret(self, t, f):
        before = self._returning
        orig_ret(self, t, f)
        if self._returning != before:
            switches.append((round(t, 3), self._returning))
    C.CpMpcController._follow_return = ret
stress_run(sys.argv[1:])
a = np.array(log)
loud = a[a[:, 1] > 20.0]
print("return weights switched (t, on):", switches)
print("last loud", loud[-1] if len(loud) else None, "n loud", len(loud))
for t0 in np.arange(1.0, 7.0, 0.25):
    m = (a[:, 0] >= t0) & (a[:, 0] < t0 + 0.25)
    if not m.any():
        break
    print(f"{t0:.2f} max {a[m, 1].max():7.1f} mean {a[m, 1].mean():7.1f}")
