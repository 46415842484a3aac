import mujoco
from surena_sim import runner, leg_clearance as lc
n = [0, 0]
orig = mujoco.mj_geomDistance
def gd(*a):
    n[0] += 1
    return orig(*a)
mujoco.mj_geomDistance = gd
oc = lc.LegClearance.closest_pairs
def cp(self, *a):
    n[1] += 1
    return oc(self, *a)
lc.LegClearance.closest_pairs = cp
runner.run("paper-rock", overrides=["duration=3", "sim.allow_short=true"], write_outputs=False, progress=False)
print(f"geomDistance calls per closest_pairs call: {n[0] / n[1]:.2f} ({n[1]} calls)")
