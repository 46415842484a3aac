"""screenk.py KNEE 'A:F;..' 'cfg k=v'...: screen.py with STAND_MIN_KNEE_RAD = KNEE (snapK's knee rule)."""
import runpy, sys
knee = float(sys.argv.pop(1))
from surena_sim.robots import adapt
adapt.STAND_MIN_KNEE_RAD = knee
sys.argv[0] = str(__import__("pathlib").Path(__file__).resolve().parents[2] / "2026-12-24-yaw-weight" / "tools" / "screen.py")
runpy.run_path(sys.argv[0], run_name="__main__")
