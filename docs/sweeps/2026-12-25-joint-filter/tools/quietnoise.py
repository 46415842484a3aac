import sys, numpy as np
from surena_sim.controller import build_controller
from surena_sim.plants import make_plant, robot_params_for
from surena_sim.runner import resolve_scenario, simulate
realistic = ["sensors.gyro_noise=0.005","sensors.accel_noise=0.05",f"sensors.encoder_resolution={2*np.pi/2**14!r}","sensors.force_noise=1.0","sensors.torque_noise=0.05"]
quiet = ["duration=0.95","sim.allow_short=true","push.0.start=0.9","push.0.duration=0.01","push.0.force=[0.0, 0.0, 0.0]"]
sc = resolve_scenario(sys.argv[1], None, [*quiet, *realistic], None)
robot = robot_params_for(sc); ctrl = build_controller(sc.controller.name, sc.controller.params, robot); plant = make_plant(sc, robot=robot)
rows = []; step = plant.step
def rec(c, p):
    s = step(c, p); rows.append((s.estimate.time_s, *ctrl.estimator.force_in_world[:2])); return s
plant.step = rec; simulate(sc, ctrl, plant)
t = np.array(rows); q = t[t[:,0]>0.2,1:3]; print(sys.argv[1], "push estimate std per axis [N]:", np.std(q,axis=0).round(1))
