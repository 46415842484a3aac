"""The stress-sweep journal: one JSON line per finished run, flushed and fsynced, for ``--resume``.

The first line is a header with the sweep's identity (scenario, controller, settings that change the
results); every further line is one finished run keyed by ``(angle_deg, push_duration_s, force_N)``. Floats
are written with ``repr`` precision (Python's JSON does), so keys read back bit-identical. A line cut short
by a kill is ignored (and cut off before the next append): only that unfinished run is redone.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from surena_sim.errors import SurenaError

_LOG = logging.getLogger(__name__)

JOURNAL_NAME = "journal.jsonl"


def run_key(angle_deg: float, push_duration_s: float, force_N: float) -> tuple[float, float, float]:
    """Return the key of one run in the journal."""
    return (float(angle_deg), float(push_duration_s), float(force_N))


@dataclass(frozen=True)
class RunRecord:
    """One finished run.

    Attributes:
        angle_deg: push direction, in [deg] (0 = +x, 90 = +y).
        push_duration_s: push duration, in [s].
        force_N: push magnitude, in [N].
        recovered: the run's verdict.
        failure: its failure reason, ``None`` when recovered.
        wall_s: wall-clock time of the run, in [s].
        metrics: a few scalar summary figures of the run (peak torque, settle time, ...).

    """

    angle_deg: float
    push_duration_s: float
    force_N: float
    recovered: bool
    failure: str | None
    wall_s: float
    metrics: Mapping[str, Any]

    @property
    def key(self) -> tuple[float, float, float]:
        """``(angle_deg, push_duration_s, force_N)``."""
        return run_key(self.angle_deg, self.push_duration_s, self.force_N)

    def to_json(self) -> dict[str, Any]:
        """Return the record as a JSON object."""
        return {
            "type": "run",
            "angle_deg": self.angle_deg,
            "push_duration_s": self.push_duration_s,
            "force_N": self.force_N,
            "recovered": self.recovered,
            "failure": self.failure,
            "wall_s": self.wall_s,
            "metrics": dict(self.metrics),
        }

    @classmethod
    def from_json(cls, obj: Mapping[str, Any]) -> RunRecord:
        """Inverse of :meth:`to_json`."""
        return cls(
            angle_deg=float(obj["angle_deg"]),
            push_duration_s=float(obj["push_duration_s"]),
            force_N=float(obj["force_N"]),
            recovered=bool(obj["recovered"]),
            failure=obj.get("failure"),
            wall_s=float(obj.get("wall_s", 0.0)),
            metrics=dict(obj.get("metrics", {})),
        )


class Journal:
    """Append-only journal of finished runs in ``out_dir / journal.jsonl``.

    Args:
        path: the journal file.
        identity: JSON-able description of the sweep; a resumed sweep must have the same one.
        resume: keep and read an existing journal (else it is replaced by a fresh one).

    """

    def __init__(self, path: Path, identity: Mapping[str, Any], resume: bool) -> None:
        self.path = Path(path)
        self.identity = json.loads(json.dumps(dict(identity)))
        self.records: dict[tuple[float, float, float], RunRecord] = {}
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if resume and self.path.exists():
            self._load()
        else:
            if self.path.exists():
                _LOG.info("replacing the journal %s (no --resume)", self.path)
            self._write_fresh()
        self._file = open(self.path, "a", encoding="utf-8")

    def _write_fresh(self) -> None:
        tmp = self.path.with_name(self.path.name + ".tmp")
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(json.dumps({"type": "header", "identity": self.identity}) + "\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)

    def _load(self) -> None:
        raw = self.path.read_bytes()
        good_end = 0
        lines = raw.split(b"\n")
        header: Mapping[str, Any] | None = None
        for i, line in enumerate(lines):
            complete = i < len(lines) - 1  # the last piece has no newline after it
            if not line.strip():
                if complete:
                    good_end += len(line) + 1
                continue
            try:
                obj = json.loads(line)
            except json.JSONDecodeError as exc:
                if complete:
                    raise SurenaError(
                        f"{self.path}: line {i + 1} is not JSON; delete the journal to start over"
                    ) from exc
                break
            if not complete:
                break  # a record whose newline never made it: treat as unfinished
            good_end += len(line) + 1
            if obj.get("type") == "header":
                header = obj.get("identity")
            elif obj.get("type") == "run":
                record = RunRecord.from_json(obj)
                self.records[record.key] = record
        if header is None:
            raise SurenaError(f"{self.path}: no header line; delete the journal to start over")
        if header != self.identity:
            diff = sorted(
                k for k in set(header) | set(self.identity) if header.get(k) != self.identity.get(k)
            )
            raise SurenaError(
                f"--resume: {self.path} was written by a sweep with other settings ({', '.join(diff)}); "
                "use the same settings or another --out"
            )
        if good_end < len(raw):
            with open(self.path, "r+b") as f:
                f.truncate(good_end)
                f.flush()
                os.fsync(f.fileno())
        _LOG.info("resuming from %s: %d finished runs", self.path, len(self.records))

    def get(self, key: tuple[float, float, float]) -> RunRecord | None:
        """Return the journaled run with this key, if any."""
        return self.records.get(key)

    def append(self, record: RunRecord) -> None:
        """Add a finished run: one line, flushed and fsynced before returning."""
        self._file.write(json.dumps(record.to_json()) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self.records[record.key] = record

    def close(self) -> None:
        """Close the file."""
        self._file.close()

    def __enter__(self) -> Journal:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
