import sys
import numpy as np, pinocchio as pin, scipy.linalg as sla
from surena_sim.runner import resolve_scenario
from surena_sim.plants import make_plant
from surena_sim import robot as rb
name = sys.argv[1]
sc = resolve_scenario("quiet-stance", None, [f"robot.name={name}"] + sys.argv[2:], None)
plant = make_plant(sc)
w = plant.wbc
model, data = w.terms.model, w.terms.data
from surena_sim.robot import mj_to_pin_q
q = mj_to_pin_q(plant.scene.initial_qpos) if True else None
pin.computeAllTerms(model, data, q, np.zeros(model.nv))
pin.ccrba(model, data, q, np.zeros(model.nv))
Ag = data.Ag.copy()
def J(frame):
    fid = model.getFrameId(frame)
    return pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
desc = plant.robot_description
Jl, Jr = J(desc.leg("left").sole_site), J(desc.leg("right").sole_site)
Jc = pin.jacobianCenterOfMass(model, data, q)
Jt = J(desc.torso_body)
C = np.vstack([Jl, Jr, Jc])
N = sla.null_space(C)
# direction of max torso omega_y per unit joint speed
for ax, name_ in ((0, "x"), (1, "y")):
    g = Jt[3 + ax] @ N
    d = N @ g / np.linalg.norm(g)
    om = Jt[3:] @ d
    H = Ag[3:] @ d
    print(f"torso about {name_}: omega {om.round(3)}, centroidal H {H.round(3)} -> H/omega {H[ax]/om[ax]:+.2f} kg m^2 (flywheel inertia {plant.robot.flywheel_inertia_kgm2})")
