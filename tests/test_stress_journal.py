"""The stress journal: exact keys, crash-cut lines, identity checks."""

import json

import pytest

from surena_sim.errors import SurenaError
from surena_sim.stress.journal import Journal, RunRecord, run_key

IDENTITY = {"scenario": {"name": "x"}, "settings": {"angles_deg": [0.0, 22.5]}}


def record(force: float, recovered: bool = True) -> RunRecord:
    return RunRecord(
        22.5, 0.05, force, recovered, None if recovered else "fell", 0.1, {"final_cp_error_m": 0.001}
    )


def test_records_read_back_bit_identical(tmp_path) -> None:
    force = 1.0 / 3.0 * 1000.0  # not representable in few digits
    with Journal(tmp_path / "j.jsonl", IDENTITY, resume=False) as j:
        j.append(record(force))
        j.append(record(2 * force, recovered=False))
    with Journal(tmp_path / "j.jsonl", IDENTITY, resume=True) as j:
        assert set(j.records) == {run_key(22.5, 0.05, force), run_key(22.5, 0.05, 2 * force)}
        got = j.get(run_key(22.5, 0.05, 2 * force))
        assert got is not None and got.force_N == 2 * force and not got.recovered and got.failure == "fell"


def test_a_line_cut_by_a_kill_is_dropped_and_truncated(tmp_path) -> None:
    path = tmp_path / "j.jsonl"
    with Journal(path, IDENTITY, resume=False) as j:
        j.append(record(100.0))
    whole = path.read_bytes()
    line = json.dumps(record(200.0).to_json()).encode()
    path.write_bytes(whole + line[: len(line) // 2])  # half a record, no newline
    with Journal(path, IDENTITY, resume=True) as j:
        assert list(j.records) == [run_key(22.5, 0.05, 100.0)]
        j.append(record(300.0))
    lines = path.read_text().splitlines()
    assert len(lines) == 3 and all(json.loads(x) for x in lines)


def test_resume_with_other_settings_is_refused(tmp_path) -> None:
    Journal(tmp_path / "j.jsonl", IDENTITY, resume=False).close()
    other = {**IDENTITY, "settings": {"angles_deg": [0.0]}}
    with pytest.raises(SurenaError, match="other settings"):
        Journal(tmp_path / "j.jsonl", other, resume=True)


def test_without_resume_the_journal_starts_over(tmp_path) -> None:
    with Journal(tmp_path / "j.jsonl", IDENTITY, resume=False) as j:
        j.append(record(100.0))
    with Journal(tmp_path / "j.jsonl", IDENTITY, resume=False) as j:
        assert j.records == {}
    assert len((tmp_path / "j.jsonl").read_text().splitlines()) == 1
