"""The five tracers' shared set-up: a scenario's controller and plant as ``surena_sim.runner.run`` builds them.

``build(toml, overrides)`` returns ``(scenario, controller, plant)``; overrides ``wbc.NAME=V`` replace whole-body
gains (after the plant's own choices, as ``../../2026-12-24-yaw-weight/tools/screen.py`` does), the others are
``--set`` strings. Call ``surena_sim.runner.simulate(scenario, controller, plant)`` after patching what to trace.
"""
import dataclasses

from surena_sim.runner import resolve_scenario  # first: it sets up headless rendering before mujoco loads
from surena_sim.controller import build_controller
from surena_sim.plants import make_plant, robot_params_for
from surena_sim.support import controller_support_inset


def build(toml, overrides):
    wbc = {k[4:].split("=")[0]: float(k.split("=")[1]) for k in overrides if k.startswith("wbc.")}
    if wbc:
        from surena_sim import wholebody

        init = wholebody.WholeBodyLayer.__init__

        def replaced(self, *a, gains=None, **kw):
            init(self, *a, gains=dataclasses.replace(gains or wholebody.WholeBodyGains(), **wbc), **kw)

        wholebody.WholeBodyLayer.__init__ = replaced
    sc = resolve_scenario(toml, None, [k for k in overrides if not k.startswith("wbc.")], None)
    robot = robot_params_for(sc)
    ctrl = build_controller(sc.controller.name, sc.controller.params, robot)
    return sc, ctrl, make_plant(sc, robot=robot, support_inset=controller_support_inset(ctrl))
