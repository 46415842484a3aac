"""Wall time of one full-body run and the share of it spent in LegClearance.write.

Usage: python time_lc.py [SCENARIO]   (default paper-rock; a short warm-up run first)
"""

import sys
import time

from surena_sim import leg_clearance as lc
from surena_sim import runner

scenario = sys.argv[1] if len(sys.argv) > 1 else "paper-rock"
spent = {"s": 0.0, "calls": 0}
original = lc.LegClearance.write


def timed_write(self, *args, **kwargs):
    """LegClearance.write, its wall time added up."""
    start = time.perf_counter()
    out = original(self, *args, **kwargs)
    spent["s"] += time.perf_counter() - start
    spent["calls"] += 1
    return out


lc.LegClearance.write = timed_write
runner.run(scenario, overrides=["duration=1.5", "sim.allow_short=true"], write_outputs=False, progress=False)
spent.update(s=0.0, calls=0)
start = time.perf_counter()
runner.run(scenario, write_outputs=False, progress=False)
wall = time.perf_counter() - start
per_call = 1e6 * spent["s"] / max(spent["calls"], 1)
print(
    f"{scenario} wall {wall:.2f} s, leg clearance {spent['s']:.2f} s ({100 * spent['s'] / wall:.0f}%),"
    f" {spent['calls']} calls, {per_call:.0f} us/call"
)
