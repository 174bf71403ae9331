"""The documented notebook executes (its code cells, in order, on a small case)."""

import json
from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).parents[1] / "analysis" / "notebooks" / "pinwheel_bistability.ipynb"
HOMEOSTAT = NOTEBOOK.parent / "homeostat.ipynb"


def _execute(path):
    """Run the notebook's code cells in order; return their namespace."""
    nb = json.loads(path.read_text())
    namespace = {"__name__": "__main__"}
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            exec(compile("".join(cell["source"]), f"{path.name} cell", "exec"), namespace)
    return namespace


@pytest.mark.slow
def test_pinwheel_notebook_executes(tmp_path, monkeypatch):
    monkeypatch.setenv("NB_SCENE", "two-gels")
    monkeypatch.setenv("NB_SEEDS", "0:2")
    monkeypatch.setenv("NB_T_END", "3")
    monkeypatch.setenv("NB_OUT", str(tmp_path / "ens"))
    monkeypatch.setenv("NB_WORKERS", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("NB_FIGURES", str(tmp_path / "figures"))
    namespace = _execute(NOTEBOOK)
    assert namespace["ds"].sizes["seed"] == 2
    assert len(namespace["outcomes"]) == 2
    # the kept results of results/four-gel, rebuilt without running anything
    assert len(namespace["points"]) >= 5
    assert "ring outcomes of 8 replica(s)" in namespace["ring_text"]["four-square-random-phase"]
    assert (tmp_path / "figures" / "regime_map.png").is_file()
    assert "ring last 2000 T0 of 32 replica(s)" in namespace["timeline_text"]
    assert (tmp_path / "figures" / "ring_timeline.png").is_file()
    # the assembly rule of issue 29 on the kept files
    assert "| pinwheel | 9 | 0.281 | [0.156, 0.454] |" in namespace["rule_text"]
    assert (tmp_path / "figures" / "classes_over_time.png").is_file()


@pytest.mark.slow
def test_homeostat_notebook_executes(tmp_path, monkeypatch):
    monkeypatch.setenv("NB_T_END", "250")
    monkeypatch.setenv("NB_PLANES", "6.3,6.7")
    monkeypatch.setenv("NB_OUT", str(tmp_path / "runs"))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace = _execute(HOMEOSTAT)
    assert namespace["heating"] > namespace["cooling"]
    (z1, s1), (z2, s2) = namespace["rows"]
    assert s1["period"] > s2["period"]
    assert (tmp_path / "runs" / "homeostat.png").exists()
