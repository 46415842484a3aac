"""``surena-sim model`` prints the model's parameter table as built."""

from __future__ import annotations

from surena_sim import robot as rb
from surena_sim.cli import main


def test_model_command_prints_a_markdown_table(capsys):
    assert main(["model"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[0] == "| quantity | value | note |" and out[1] == "|---|---|---|"
    rows = [line.strip("|").split(" | ") for line in out[2:]]
    assert all(len(r) == 3 for r in rows)
    values = {r[0].strip(): r[1].strip() for r in rows}
    model = rb.load_mujoco_model()
    assert values["mass"] == f"{model.body_subtreemass[1]:.2f} kg"
    assert values["joint `waist_pitch`"] == f"{model.actuator('waist_pitch').ctrlrange[1]:g} N m"
    assert len([k for k in values if k.startswith("joint `")]) == model.nu


def test_model_command_plain_text(capsys):
    assert main(["model", "--no-markdown"]) == 0
    out = capsys.readouterr().out
    assert "|" not in out and "trunk inertia" in out
