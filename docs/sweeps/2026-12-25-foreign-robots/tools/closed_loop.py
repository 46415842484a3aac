"""The five tracers' shared set-up: a scenario's controller and plant as ``surena_sim.runner.run`` builds them.

``build(toml, overrides)`` returns ``(scenario, controller, plant)`` (``surena_sim.runner.build_closed_loop``);
overrides ``wbc.NAME=V`` replace whole-body gains (``replace_gains``: after the plant's own choices, as
``../../2026-12-24-yaw-weight/tools/screen.py`` does), the others are ``--set`` strings. Call ``surena_sim.runner.simulate(scenario, controller, plant)`` after patching what to trace.
"""
import dataclasses

from surena_sim.runner import build_closed_loop, resolve_scenario  # first: headless rendering before mujoco


def replace_gains(overrides):
    """Apply the ``wbc.NAME=V`` overrides to every ``WholeBodyLayer`` built from now on (after the plant's own
    choices of gains); return the other overrides."""
    wbc = {k[4:].split("=")[0]: float(k.split("=")[1]) for k in overrides if k.startswith("wbc.")}
    if wbc:
        from surena_sim import wholebody

        init = wholebody.WholeBodyLayer.__init__

        def replaced(self, *a, gains=None, **kw):
            init(self, *a, gains=dataclasses.replace(gains or wholebody.WholeBodyGains(), **wbc), **kw)

        wholebody.WholeBodyLayer.__init__ = replaced
    return [k for k in overrides if not k.startswith("wbc.")]


def build(toml, overrides):
    sc = resolve_scenario(toml, None, replace_gains(overrides), None)
    ctrl, plant = build_closed_loop(sc)
    return sc, ctrl, plant
