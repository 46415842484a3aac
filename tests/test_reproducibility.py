"""Same scenario and seed, same bits: twice in one process and in processes with other heap layouts.

The full body (MuJoCo + estimate + cp_mpc + whole-body QP, two ProxQP solvers) on each terrain, and the
lipm plant, every bundled scenario, shortened to 1.2 s with the push at 0.4 s (the solves after a push are
where proxsuite's vectorised builds went apart). Each process runs with another ``PYTHONHASHSEED`` and
another heap ballast allocated first; the traces are compared as ``trace.csv`` text and as the raw float64
bits of every column (stricter than the CSV's 9 digits).
"""

import json
import os
import subprocess
import sys

import pytest

from surena_sim import proxsuite_build

BUNDLED = ["quiet-stance", "paper-double-support", "paper-lumber", "paper-rock"]

_RUNS = """
import hashlib, json, sys
import numpy as np
# another heap history: blocks of many sizes, kept alive for the whole run
ballast = [np.empty(1 + (7 * k) % 613) for k in range(int(sys.argv[2]))]
ballast += [bytearray(1 + (13 * k) % 4099) for k in range(int(sys.argv[2]))]
from surena_sim import proxsuite_build, runner
from surena_sim.output.trace import format_trace_csv

def digests(name):
    overrides = [f'sim.plant="{sys.argv[1]}"', "duration=1.2"]
    if name != "quiet-stance":
        overrides += ["sim.allow_short=true", "push.0.start=0.4"]
    result = runner.run(name, overrides=overrides, seed=3, write_outputs=False, progress=False)
    columns = {c: result.trace[c] for c in runner.COLUMNS}
    raw = hashlib.sha256(b"".join(np.ascontiguousarray(v, dtype=float).tobytes() for v in columns.values()))
    csv = hashlib.sha256(format_trace_csv(columns).encode())
    return [csv.hexdigest(), raw.hexdigest(), len(result.trace["time_s"])]

out = {"build": proxsuite_build.loaded_build()}
for name in sys.argv[4:]:
    out[name] = [digests(name) for _ in range(int(sys.argv[3]))]
print(json.dumps(out))
"""


def _digests(plant: str, hash_seed: int, ballast: int, repeats: int, names: list[str]) -> dict:
    env = dict(os.environ, PYTHONHASHSEED=str(hash_seed))
    env.pop(proxsuite_build.BUILD_ENV, None)
    done = subprocess.run(
        [sys.executable, "-c", _RUNS, plant, str(ballast), str(repeats), *names],
        env=env,
        check=True,
        capture_output=True,
        text=True,
        timeout=900,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.slow
@pytest.mark.parametrize("plant", ["mujoco", "lipm"])
def test_every_bundled_scenario_is_bit_identical_in_one_process_and_across_processes(plant):
    first = _digests(plant, hash_seed=1, ballast=0, repeats=2, names=BUNDLED)
    second = _digests(plant, hash_seed=2, ballast=3000, repeats=1, names=BUNDLED)
    assert first["build"] == second["build"] == "plain"
    for name in BUNDLED:
        (csv_a, raw_a, rows), (csv_b, raw_b, _) = first[name]
        (csv_c, raw_c, _) = second[name][0]
        assert rows == 1200, name  # 1.2 s at 1 kHz: the push and 0.75 s after it are in the trace
        assert (csv_a, raw_a) == (csv_b, raw_b), f"{plant} {name}: two runs in one process differ"
        assert (csv_a, raw_a) == (csv_c, raw_c), f"{plant} {name}: another hash seed and heap layout differ"


def test_the_plain_build_is_the_default_and_the_variable_selects_another():
    assert proxsuite_build.loaded_build() == "plain"
    code = "from surena_sim import proxsuite_build as b; print(b.loaded_build())"
    env = dict(os.environ, **{proxsuite_build.BUILD_ENV: "auto"})
    auto = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    # proxsuite's own choice: the widest build this CPU runs (plain only on a CPU without AVX2)
    assert auto.stdout.strip() in ("plain", "avx2", "avx512")
    env[proxsuite_build.BUILD_ENV] = "fastest"
    bad = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert bad.returncode != 0 and "SURENA_PROXSUITE_BUILD='fastest': valid values are" in bad.stderr


def test_ballast_changes_the_heap_layout():
    """The ballast does what the reproducibility test relies on: the same allocation lands elsewhere."""
    code = (
        "import sys, numpy as np\n"
        "b = [np.empty(1 + (7 * k) % 613) for k in range(int(sys.argv[1]))]\n"
        "print(np.empty(71 * 71).ctypes.data)"
    )
    addresses = {
        subprocess.run(
            [sys.executable, "-c", code, str(n)], capture_output=True, text=True, check=True
        ).stdout.strip()
        for n in (0, 3000)
    }
    assert len(addresses) == 2, addresses


def test_importing_the_package_defaults_blas_to_one_thread_and_keeps_a_users_choice():
    """Before scipy loads (controller set-up was ~1 s of thread wake-ups per run on 2 cores without it)."""
    code = (
        "import os, sys\n"
        "import surena_controllers.cp_mpc\n"
        "assert 'scipy.linalg' in sys.modules\n"
        "print(os.environ['OPENBLAS_NUM_THREADS'])"
    )
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    args = {"capture_output": True, "text": True, "check": True}
    assert subprocess.run([sys.executable, "-c", code], env=env, **args).stdout.strip() == "1"
    env["OPENBLAS_NUM_THREADS"] = "2"
    assert subprocess.run([sys.executable, "-c", code], env=env, **args).stdout.strip() == "2"
