"""`examples/quickstart.ipynb` runs top to bottom as written, on a PATH with no ffmpeg."""

import shutil
from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "quickstart.ipynb"


@pytest.mark.slow
def test_the_quickstart_notebook_runs_as_written(tmp_path, monkeypatch) -> None:
    import nbformat
    from nbclient import NotebookClient

    empty = tmp_path / "empty-bin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))  # the kernel inherits it: no system ffmpeg can be found
    monkeypatch.setenv("SURENA_NO_PROGRESS", "1")
    assert shutil.which("ffmpeg") is None
    nb = nbformat.read(NOTEBOOK, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "commit it without outputs"
    client = NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()  # raises CellExecutionError on the first failing cell
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "recovered: True" in text
    # the first cell is the README's Python example (test_media_ffmpeg checks it is): its print, its video
    first = next(o for o in nb.cells if o.cell_type == "code").outputs
    assert "".join(o.get("text", "") for o in first if o.output_type == "stream").startswith("True [")
    frames = int(text.split(" frames x height")[0].rsplit("(", 1)[1].split(",")[0])
    assert frames > 200
    assert "angle_deg,max_force_N" in text and len(text.split("angle_deg")[1].strip().splitlines()) == 5
    data = [o["data"] for o in outputs if o.output_type in ("display_data", "execute_result")]
    assert sum("image/png" in d for d in data) == 2  # the run's plot and the stress map
    assert any("<video" in d.get("text/html", "") for d in data)  # the video, inline
    assert (tmp_path / "runs" / "paper-rock-cp_mpc" / "video.mp4").stat().st_size > 100_000
