"""Robustness curves: the stress map per value of one scenario key (``surena-sim stress ... --vary``).

``--vary KEY=V1,V2,...`` runs the whole sweep once per value (``--set KEY=V`` on the scenario), each in its
own folder ``<out>/vary/<KEY>=<V>/`` with its own journal (so ``--resume`` and the backends work as for one
map), then writes into ``<out>``:

- ``robustness.csv``: one row per value: ``key, value, terrain, min_ratio, mean_ratio`` and
  ``ratio_<angle>deg`` per direction (the capacity of each direction: max recoverable force / bound);
- ``robustness.png``: capacity (min and mean ratio) against the value, one curve per terrain (more
  terrains come from ``--overlay`` folders holding a ``robustness.csv`` of the same key).

Values are TOML values (``0.002``, ``[0.0, 0.01, 0.0]``, ``"rock"``); commas inside brackets belong to
the value.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

from surena_sim.errors import SurenaError
from surena_sim.output.atomic import atomic_path, atomic_write_text


def parse_vary(text: str) -> tuple[str, list[str]]:
    """Split ``KEY=V1,V2,...`` into the key and the value texts (commas inside ``[]`` kept)."""
    key, sep, rest = text.partition("=")
    key = key.strip()
    if not sep or not key or not rest.strip():
        raise SurenaError(f"--vary: expected KEY=V1,V2,..., got {text!r}")
    values, depth, cur = [], 0, ""
    for ch in rest:
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        if ch == "," and depth == 0:
            values.append(cur.strip())
            cur = ""
        else:
            cur += ch
    values.append(cur.strip())
    if any(not v for v in values) or depth != 0:
        raise SurenaError(f"--vary: empty or unbalanced value in {text!r}")
    if len(set(values)) != len(values):
        raise SurenaError(f"--vary: repeated value in {text!r}")
    return key, values


def value_folder(out_dir: Path, key: str, value: str) -> Path:
    """Return the sweep folder of one value."""
    safe = "".join(c if c.isalnum() or c in "-_.+" else "_" for c in value)
    return Path(out_dir) / "vary" / f"{key}={safe}"


def rows_for(key: str, value: str, terrain: str, directions: Sequence) -> dict[str, object]:
    """One ``robustness.csv`` row from a sweep's direction results (first push duration only)."""
    first = min(d.push_duration_s for d in directions)
    ratios = {d.angle_deg: d.ratio for d in directions if d.push_duration_s == first}
    finite = [r for r in ratios.values() if math.isfinite(r)]
    row: dict[str, object] = {
        "key": key,
        "value": value,
        "terrain": terrain,
        "min_ratio": min(finite) if finite else math.nan,
        "mean_ratio": sum(finite) / len(finite) if finite else math.nan,
    }
    for angle in sorted(ratios):
        row[f"ratio_{angle:g}deg"] = ratios[angle]
    return row


def csv_text(rows: Sequence[dict[str, object]]) -> str:
    """``robustness.csv`` content (columns: the union of the rows' keys, in first-seen order)."""
    columns: list[str] = []
    for row in rows:
        columns += [c for c in row if c not in columns]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        out = []
        for c in columns:
            v = row.get(c, "")
            out.append(f"{v:.4f}" if isinstance(v, float) and math.isfinite(v) else ("nan" if v != v else v))
        writer.writerow(out)
    return buf.getvalue()


def read_csv(path: Path) -> list[dict[str, str]]:
    """Rows of a ``robustness.csv``."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _numeric(value: str) -> float | None:
    try:
        return float(value)
    except ValueError:
        return None


def write_plot(rows: Sequence[dict[str, str]], path: Path, key: str) -> Path:
    """``robustness.png``: min / mean capacity ratio against the value, one curve per terrain."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    terrains = sorted({r["terrain"] for r in rows})
    labels = list(dict.fromkeys(r["value"] for r in rows))
    numeric = all(_numeric(v) is not None for v in labels)
    for terrain in terrains:
        sub = [r for r in rows if r["terrain"] == terrain]
        xs = [_numeric(r["value"]) if numeric else labels.index(r["value"]) for r in sub]
        order = sorted(range(len(sub)), key=lambda i: xs[i])
        x = [xs[i] for i in order]
        (line,) = ax.plot(x, [float(sub[i]["min_ratio"]) for i in order], "o-", label=f"{terrain}: min")
        ax.plot(
            x,
            [float(sub[i]["mean_ratio"]) for i in order],
            "s--",
            color=line.get_color(),
            alpha=0.6,
            label=f"{terrain}: mean",
        )
    if not numeric:
        ax.set_xticks(range(len(labels)), labels, rotation=20)
    ax.set_xlabel(key)
    ax.set_ylabel("capacity: max recoverable force / bound")
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Push capacity against {key}")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return Path(path)


def write_results(
    rows: Sequence[dict[str, object]], out_dir: Path, key: str, overlays: Sequence[Path] = ()
) -> dict[str, Path]:
    """Write ``robustness.csv`` (this sweep's rows) and ``robustness.png`` (with the overlays' rows)."""
    out_dir = Path(out_dir)
    text = csv_text(rows)
    csv_path = atomic_write_text(out_dir / "robustness.csv", text)
    plot_rows = read_csv(csv_path)
    for folder in overlays:
        other = Path(folder) / "robustness.csv"
        if not other.is_file():
            raise SurenaError(f"--overlay {folder}: no robustness.csv there")
        plot_rows += [r for r in read_csv(other) if r.get("key") == key]
    png = write_plot(plot_rows, out_dir / "robustness.png", key)
    return {"csv": csv_path, "png": png}
