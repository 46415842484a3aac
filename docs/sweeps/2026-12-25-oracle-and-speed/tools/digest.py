"""Raw-bit digests of five short full-body runs: the same digests before and after a change = the same bits.

Usage: python digest.py [DURATION_S]   (default 2.5 s, seed 3; run it on a checkout, e.g.
PYTHONPATH=CHECKOUT:CHECKOUT/.pp, and on the one to compare with)
"""

import hashlib
import sys

import numpy as np

from surena_sim import runner

REALISTIC = [
    "sensors.gyro_noise=0.005",
    "sensors.encoder_resolution=3.835e-4",
    "sensors.force_noise=1.0",
    "sim.control_delay=0.002",
    "mismatch.mass_scale=1.05",
]
CASES = [
    ("paper-rock", []),
    ("paper-lumber", []),
    ("paper-double-support", []),
    ("paper-rock", ['robot.name="unitree_g1"', "robot.scale_push=true"]),
    ("paper-rock", REALISTIC),
]
duration = sys.argv[1] if len(sys.argv) > 1 else "2.5"
for name, extra in CASES:
    overrides = [f"duration={duration}", "sim.allow_short=true", *extra]
    result = runner.run(name, overrides=overrides, seed=3, write_outputs=False, progress=False)
    columns = (np.ascontiguousarray(result.trace[c], dtype=float).tobytes() for c in runner.COLUMNS)
    print(hashlib.sha256(b"".join(columns)).hexdigest()[:16], name, " ".join(extra), flush=True)
