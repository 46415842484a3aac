"""`python -m surena_sim.compare`: the README comparison table matches the runs it summarises."""

import re

from surena_sim import compare, runner


def test_table_rows_match_direct_runs(tmp_path, capsys) -> None:
    out = tmp_path / "comparison.md"
    code = compare.main(
        [
            "--plant",
            "lipm",
            "--scenarios",
            "paper-rock",
            "--controllers",
            "cp_cmp,ankle_cp",
            "--output",
            str(out),
        ]
    )
    assert code == 0
    text = out.read_text()
    assert text.startswith("## Comparison of the built-in controllers")
    assert "python -m surena_sim.compare --plant lipm" in text
    rows = {
        m[0]: m
        for m in re.findall(r"^\| paper-rock \| (\w+) \| (.*?) \| (.*?) \| (.*?) \| (.*?) \|$", text, re.M)
    }
    assert set(rows) == {"cp_cmp", "ankle_cp"}
    for name in ("cp_cmp", "ankle_cp"):
        s = runner.run(
            "paper-rock", controller=name, overrides=['sim.plant="lipm"'], write_outputs=False
        ).summary
        _, recovered, torque, cp_error, _settle = rows[name]
        assert recovered.startswith("yes" if s["recovered"] else "no")
        tx, ty = (float(v) for v in torque.split(" / "))
        assert (tx, ty) == (round(s["max_flywheel_torque_Nm"][0]), round(s["max_flywheel_torque_Nm"][1]))
        assert float(cp_error) == round(1000 * s["final_cp_error_m"], 1)
    # the printed table is the written one
    printed = capsys.readouterr().out
    assert printed.split("wrote")[0].strip() in text
    assert rows["cp_cmp"][1] == "yes" and rows["ankle_cp"][1].startswith("no (fell")
