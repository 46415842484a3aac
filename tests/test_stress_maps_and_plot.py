"""The overlay plot command and the docs/maps regeneration, on small lipm sweeps."""

import json
import shutil
import subprocess
import sys

import pytest

from surena_sim import docs_maps


def fake_stress_json(path, controller, forces):
    angles = [0.0, 90.0, 180.0, 270.0]
    directions = [
        {
            "angle_deg": a,
            "push_duration_s": 0.05,
            "max_force_N": f,
            "bound_force_N": 700.0,
            "lower_bound_only": f >= 700.0,
        }
        for a, f in zip(angles, forces, strict=True)
    ]
    path.mkdir()
    data = {"scenario": "paper-rock", "controller": controller, "plant": "lipm", "directions": directions}
    (path / "stress.json").write_text(json.dumps(data))


def test_plot_overlays_sweeps_from_their_folders(tmp_path) -> None:
    fake_stress_json(tmp_path / "a", "cp_mpc", [500.0, 450.0, 480.0, 700.0])
    fake_stress_json(tmp_path / "b", "ankle_cp", [0.0, 0.0, 0.0, 0.0])
    out = tmp_path / "combined.png"
    cmd = [
        sys.executable,
        "-m",
        "surena_sim.stress.plot",
        str(tmp_path / "a"),
        str(tmp_path / "b"),
        "-o",
        str(out),
    ]
    result = subprocess.run(cmd, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    missing = subprocess.run(
        [*cmd[:3], str(tmp_path / "nowhere"), "-o", str(out)], capture_output=True, text=True
    )
    assert missing.returncode == 2 and "no stress.json" in missing.stderr


# the small regeneration every docs_maps run below draws: two controllers, two directions on the lipm rock
_ROCK_TWO = ("--plant", "lipm", "--terrains", "rock", "--controllers", "cp_cmp,ankle_cp", "--directions", "2")


def _rock_rows(ratios_md) -> list[str]:
    """The rock rows of a ``ratios.md``."""
    return [line for line in ratios_md.read_text().splitlines() if line.startswith("| rock |")]


@pytest.mark.slow
def test_docs_maps_regenerates_figures_and_ratios(tmp_path) -> None:
    code = docs_maps.main(
        [
            *_ROCK_TWO,
            "--tolerance",
            "80",
            "--backend",
            "serial",
            "--runs-dir",
            str(tmp_path / "runs"),
            "--out",
            str(tmp_path / "maps"),
            "--no-progress",
        ]
    )
    assert code == 0
    assert (tmp_path / "maps" / "rock.png").stat().st_size > 10_000
    ratios = (tmp_path / "maps" / "ratios.md").read_text()
    ankle = next(line for line in ratios.splitlines() if line.startswith("| rock | ankle_cp"))
    assert ankle == "| rock | ankle_cp | 0.00 | 0.00 |"  # the CoP cannot move on a point
    for name in ("cp_cmp", "ankle_cp"):
        assert (tmp_path / "runs" / "lipm" / f"rock-{name}" / "stress.csv").exists()
    # --from draws the same table from the finished sweeps and runs nothing
    runs = tmp_path / "runs" / "lipm"
    assert docs_maps.main([*_ROCK_TWO, "--from", str(runs), "--out", str(tmp_path / "again")]) == 0
    table = _rock_rows(tmp_path / "maps" / "ratios.md")
    assert _rock_rows(tmp_path / "again" / "ratios.md") == table
    again = (tmp_path / "again" / "ratios.md").read_text()
    assert "drawn from" in again and "runs simulated" not in again
    # --from twice: each map from the last directory holding it
    later = tmp_path / "later"
    shutil.copytree(runs / "rock-cp_cmp", later / "rock-cp_cmp")
    code = docs_maps.main(
        [*_ROCK_TWO, "--from", str(runs), "--from", str(later), "--out", str(tmp_path / "both")]
    )
    assert code == 0
    assert _rock_rows(tmp_path / "both" / "ratios.md") == table
    both = (tmp_path / "both" / "ratios.md").read_text()
    assert f"drawn from {later / 'rock-cp_cmp'}" in both
    assert f"drawn from {runs / 'rock-ankle_cp'}" in both
    # a sweep of another shape is a one-line error, exit 2
    assert (
        docs_maps.main(
            [
                *("--plant", "lipm", "--terrains", "rock", "--controllers", "cp_cmp", "--directions", "8"),
                *("--from", str(tmp_path / "runs" / "lipm"), "--out", str(tmp_path / "bad")),
            ]
        )
        == 2
    )
    assert not (tmp_path / "bad").exists()
