"""stress_run.py: one stress run as ``surena-sim stress`` runs it, for this folder's tools."""

from surena_sim import runner
from surena_sim.scenario import load_scenario
from surena_sim.stress import sweep


def stress_run(argv):
    """Run ``SCEN ANGLE FORCE [k=v ...]`` (``argv`` without the program name): 0.05 s at the CoM; the result."""
    scen, angle, force = argv[0], float(argv[1]), float(argv[2])
    base = load_scenario(scen, argv[3:])
    settings = sweep.StressSettings(controller=base.controller.name)
    scenario = sweep.stress_scenario(base, settings, angle, settings.durations_s[0], force)
    result = runner.run(scenario, progress=False, write_outputs=False)
    print(result.recovered, result.summary.get("failure"))
    return result
