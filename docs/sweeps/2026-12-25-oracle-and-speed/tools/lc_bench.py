"""Time LegClearance.closest_pairs on a state captured from a paper-rock run (legs within reach).

Usage: python lc_bench.py   (from a checkout; prints microseconds per call, 6000 calls)
Run it on two checkouts one after the other (PYTHONPATH=CHECKOUT:CHECKOUT/.pp) to compare them.
"""

import timeit

from surena_sim import leg_clearance as lc
from surena_sim import runner

captured = {}
original = lc.LegClearance.closest_pairs


def capture(self, data, v, side):
    """Keep the first state whose legs are within the rows' activation distance."""
    if "state" not in captured and self.last_min_distance_m < self.activation_m:
        captured["state"] = (self, data.copy(), v.copy(), side)
    return original(self, data, v, side)


lc.LegClearance.closest_pairs = capture
runner.run(
    "paper-rock", overrides=["duration=1.3", "sim.allow_short=true"], write_outputs=False, progress=False
)
lc.LegClearance.closest_pairs = original
rows, data, v, side = captured["state"]
n = 6000
us = timeit.timeit(lambda: rows.closest_pairs(data, v, side), number=n) / n * 1e6
pairs = len(rows.closest_pairs(data, v, side))
print(f"closest_pairs {us:.1f} us, {pairs} pairs, min {rows.last_min_distance_m:.3f} m")
