"""The documented notebook executes (its code cells, in order, on a small case)."""

import json
from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).parents[1] / "analysis" / "notebooks" / "pinwheel_bistability.ipynb"


@pytest.mark.slow
def test_pinwheel_notebook_executes(tmp_path, monkeypatch):
    monkeypatch.setenv("NB_SCENE", "two-gels")
    monkeypatch.setenv("NB_SEEDS", "0:2")
    monkeypatch.setenv("NB_T_END", "3")
    monkeypatch.setenv("NB_OUT", str(tmp_path / "ens"))
    monkeypatch.setenv("NB_WORKERS", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = json.loads(NOTEBOOK.read_text())
    namespace = {"__name__": "__main__"}
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            exec(compile("".join(cell["source"]), f"{NOTEBOOK.name} cell", "exec"), namespace)
    assert namespace["ds"].sizes["seed"] == 2
    assert len(namespace["outcomes"]) == 2


HOMEOSTAT = NOTEBOOK.parent / "homeostat.ipynb"


@pytest.mark.slow
def test_homeostat_notebook_executes(tmp_path, monkeypatch):
    monkeypatch.setenv("NB_T_END", "250")
    monkeypatch.setenv("NB_PLANES", "6.3,6.7")
    monkeypatch.setenv("NB_OUT", str(tmp_path / "runs"))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = json.loads(HOMEOSTAT.read_text())
    namespace = {"__name__": "__main__"}
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            exec(compile("".join(cell["source"]), f"{HOMEOSTAT.name} cell", "exec"), namespace)
    assert namespace["heating"] > namespace["cooling"]
    (z1, s1), (z2, s2) = namespace["rows"]
    assert s1["period"] > s2["period"]
    assert (tmp_path / "runs" / "homeostat.png").exists()
