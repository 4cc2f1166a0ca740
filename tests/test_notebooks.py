"""Every notebook in notebooks/ runs top to bottom (short-run flag, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


@pytest.mark.notebook
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path, monkeypatch):
    monkeypatch.setenv("ROBCTL_SHORT_RUN", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("PYTHONWARNINGS", "error::DeprecationWarning:drake_robctl")
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors


#: Notebook number of each chapter, by the experiment-id prefix of its chapter.
CHAPTER_NOTEBOOKS = {"ch1": "01", "ch2": "02", "ch3": "03", "ch4": "04", "ch5": "05",
                     "ch6": "06", "dob": "07", "spbm": "08"}


def test_every_report_chapter_has_a_notebook_that_builds_through_the_schemes():
    from drake_robctl.experiments.registry import experiments

    chapters = {e.id.split("-")[0] for e in experiments()}
    assert chapters == set(CHAPTER_NOTEBOOKS), "a chapter without a notebook entry"
    by_number = {p.name[:2]: p for p in NOTEBOOKS}
    for chapter, number in CHAPTER_NOTEBOOKS.items():
        assert number in by_number, f"chapter {chapter}: no notebook {number}_*.ipynb"
        nb = nbformat.read(by_number[number], as_version=4)
        code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
        name = by_number[number].name
        assert "drake_robctl.schemes" in code, f"{name} does not build through drake_robctl.schemes"
        assert "DiagramBuilder" not in code, f"{name} wires a diagram of its own"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_is_committed_with_its_outputs(path):
    """Each notebook was run top to bottom (``scripts/execute_notebooks``) and shows its results
    on GitHub and in Jupyter before anyone runs it: every code cell executed in order, no error,
    no warning on stderr, and the picture of a block scheme among the outputs."""
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code" and c.source.strip()]
    counts = [c.execution_count for c in code]
    assert counts == list(range(1, len(code) + 1)), (
        f"{path.name}: cells not executed top to bottom ({counts}); run scripts/execute_notebooks")
    outputs = [o for c in code for o in c.get("outputs", [])]
    errors = [o.get("ename") for o in outputs if o.get("output_type") == "error"]
    assert not errors, f"{path.name} carries error outputs: {errors}"
    stderr = [o.get("text", "") for o in outputs
              if o.get("output_type") == "stream" and o.get("name") == "stderr"]
    assert not [t for t in stderr if "Traceback" in t or "Warning" in t], (
        f"{path.name} prints warnings: {stderr}")
    kinds = {k for o in outputs for k in o.get("data", {})}
    assert "image/png" in kinds or "image/svg+xml" in kinds, f"{path.name} shows no picture"
    assert "image/svg+xml" in kinds, f"{path.name} shows no block-scheme picture"
