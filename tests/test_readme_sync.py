"""The README's model table is the one `surena-sim model` prints from the model as built."""

from pathlib import Path

from surena_sim.commands.model import format_table
from surena_sim.robot import load_mujoco_model, parameter_table

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_model_table_matches_the_model():
    text = README.read_text()
    begin, end = "<!-- model-table:begin -->", "<!-- model-table:end -->"
    assert begin in text and end in text
    in_readme = text.split(begin, 1)[1].split(end, 1)[0].strip()
    assert in_readme == format_table(parameter_table(load_mujoco_model()), markdown=True).strip()


def test_readme_has_the_quick_start_commands():
    text = README.read_text()
    assert "make demo" in text and "make test" in text
