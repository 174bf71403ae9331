"""The error-against-run-time figure of saved precision runs (studies.numerics.precision_figure)."""

import numpy as np

from studies.numerics.precision_figure import main, rows_of


def _run(path, period, offset, dt, wall):
    t = np.arange(0.0, 200.0, 0.25)
    centroid = np.zeros((t.size, 3))
    centroid[:, 0] = offset * t / t[-1]  # drifts away linearly, to ``offset`` at the end
    np.savez(path, t=t, v=np.sin(2 * np.pi * t / period), centroid=centroid, wall=wall,
             steps=int(200 / dt), dt=dt)
    return str(path)


def test_rows_give_the_period_and_centroid_errors_against_the_reference(tmp_path):
    ref = dict(np.load(_run(tmp_path / "ref.npz", 50.0, 0.0, 0.01, 100.0)))
    a = _run(tmp_path / "a.npz", 50.5, 0.1, 0.125, 10.0)
    b = _run(tmp_path / "b.npz", 50.1, 0.02, 0.0625, 20.0)
    rows = rows_of([("old", a), ("old", b)], ref)
    assert [row[1] for row in rows] == [0.125, 0.0625]  # larger dt first within a code
    (_, _, wall_a, pe_a, ce_a), (_, _, _, pe_b, ce_b) = rows
    assert wall_a == 10.0
    assert abs(pe_a - 0.01) < 1e-3 and abs(pe_b - 0.002) < 5e-4
    assert abs(ce_a - 0.1) < 1e-12 and abs(ce_b - 0.02) < 1e-12


def test_the_command_prints_the_table_and_writes_the_figure(tmp_path, capsys):
    ref = _run(tmp_path / "ref.npz", 50.0, 0.0, 0.01, 100.0)
    old = _run(tmp_path / "old.npz", 50.5, 0.1, 0.125, 30.0)
    new = _run(tmp_path / "new.npz", 50.5, 0.1, 0.125, 10.0)
    out = tmp_path / "wp.png"
    main(["--reference", ref, "--run", f"before={old}", "--run", f"now={new}", "--out", str(out)])
    text = capsys.readouterr().out
    assert "| before | 0.125 | 30.0 |" in text and "| now | 0.125 | 10.0 |" in text
    assert out.stat().st_size > 1000
