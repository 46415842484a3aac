"""Plants behind one interface (:class:`~surena_sim.plants.base.Plant`), and the factory that builds them.

``mujoco``: the full-body robot in MuJoCo with the whole-body layer (``plants/mujoco.py``).
``lipm``: the paper's abstract LIPM + flywheel model (``plants/lipm.py``), fed the balance command directly.
Both are imported on first use, so a missing or broken one only fails the runs that ask for it.
"""

from __future__ import annotations

import importlib
import logging
from dataclasses import replace
from typing import TYPE_CHECKING

from surena_sim.errors import ModelError, SurenaError
from surena_sim.output.video import configure_headless_gl
from surena_sim.state import RobotParams

if TYPE_CHECKING:
    from surena_sim.plants.base import Plant
    from surena_sim.scenario import Scenario
    from surena_sim.support import SupportInset

_LOG = logging.getLogger(__name__)

configure_headless_gl()  # the mujoco plant imports mujoco, which fixes its GL backend on import

__all__ = ["make_plant", "plant_available", "robot_params_for"]


def _import(module: str, what: str):
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name == module or (exc.name and module.startswith(exc.name + ".")):
            raise ModelError(f"{what} is not available: {module} is not installed yet") from exc
        raise


def plant_available(name: str) -> str | None:
    """``None`` if plant ``name`` can be imported, else why not (for test skips and ``list``)."""
    module = {"mujoco": "surena_sim.plants.mujoco", "lipm": "surena_sim.plants.lipm"}.get(name)
    if module is None:
        return f"unknown plant {name!r}"
    try:
        importlib.import_module(module)
    except Exception as exc:
        return f"{module}: {type(exc).__name__}: {exc}"
    return None


def robot_params_for(scenario: Scenario, believed: bool = True) -> RobotParams:
    """Reduced-model parameters of the robot a scenario runs.

    Measured from the scenario's robot (``[robot]``, default ``surena3``; ``surena_sim.robot.robot_params``)
    in its standing keyframe; with ``robot.flywheel = "joints"`` (the default) the flywheel's inertia and
    angle limits are those the joints make in the scenario's stance (terrain and support: the initial state
    the plants start from; ``surena_sim.robot.with_joint_flywheel``), and on the ``mujoco`` plant the map
    of the torso's lean to that flywheel's angle (``flywheel_lean``; the ``lipm`` plant's lean is its angle).
    Only the ``lipm`` plant may fall
    back to the paper's Table I values when the model cannot be loaded; that is logged as a warning. On the
    ``mujoco`` plant these are what the controllers believe: ``[mismatch]`` applied (the lipm plant
    simulates with them, so there the mismatch does not apply), unless ``believed`` is false: then they
    are the simulated robot's own (the capturability bound is the real robot's limit, not the belief's).

    Raises:
        ModelError: the model cannot be loaded and the plant is ``mujoco``.

    """
    try:
        robot = _import("surena_sim.robot", "the robot model")
        selection = _import("surena_sim.robots.selection", "the robot registry")
        scene_module = _import("surena_sim.scene", "the scene builder")
        description = selection.robot_for(scenario)
        params = robot.robot_params(robot=description, flywheel="composite")
        if scenario.robot.flywheel == "joints":
            scene = scene_module.build_scene(
                scenario.terrain.kind,
                scenario.stance.support,
                scenario.terrain.friction,
                scenario.sim.timestep,
                robot=description,
            )
            params = robot.with_joint_flywheel(
                params, scene.model, scene.initial_qpos, scene.stance_sides, description
            )
            if scenario.sim.plant != "mujoco":  # the lipm plant's lean is its flywheel's angle
                params = replace(params, flywheel_lean=None)
        if believed and scenario.sim.plant == "mujoco" and not scenario.mismatch.is_identity:
            from surena_sim.estimation.mismatch import mismatched_robot_params

            params = mismatched_robot_params(params, scenario.mismatch)
        return params
    except (SurenaError, ValueError, OSError) as exc:
        if scenario.sim.plant != "lipm":
            raise ModelError(f"cannot load the robot model: {exc}") from exc
        _LOG.warning("robot model unavailable (%s); the lipm plant uses the paper's Table I parameters", exc)
        return RobotParams.table_i()


def make_plant(
    scenario: Scenario,
    oracle: bool = False,
    robot: RobotParams | None = None,
    support_inset: SupportInset | None = None,
) -> Plant:
    """Build the plant ``scenario.sim.plant`` for a scenario.

    Args:
        scenario: the validated scenario.
        oracle: pass the true push to the controller in the estimates (an oracle-mode controller).
        robot: reduced-model parameters (default: :func:`robot_params_for`); used by ``lipm``.
        support_inset: the balance controller's safety inset of the footprint
            (:func:`surena_sim.support.controller_support_inset`),
            which the ``mujoco`` plant's whole-body layer applies to a beam strip; ``None``: the default.

    Raises:
        ModelError: the plant's module or the model it needs is missing.

    """
    if scenario.sim.plant == "lipm":
        lipm = _import("surena_sim.plants.lipm", "the lipm plant")
        scene = _import("surena_sim.scene", "the scene builder (support polygon of the stance)")
        params = robot if robot is not None else robot_params_for(scenario)
        selection = _import("surena_sim.robots.selection", "the robot registry")
        support = scene.nominal_support_polygon(
            scenario.terrain.kind, scenario.stance.support, robot=selection.robot_for(scenario)
        )
        return lipm.LipmPlant(scenario, params, support, 1.0 / scenario.sim.control_rate, oracle=oracle)
    if scenario.sim.plant == "mujoco":
        mujoco_plant = _import("surena_sim.plants.mujoco", "the mujoco plant")
        return mujoco_plant.MujocoPlant(scenario, oracle=oracle, support_inset=support_inset)
    raise ModelError(f"sim.plant: unknown plant {scenario.sim.plant!r} (valid: mujoco, lipm)")
