"""Every command checks its output paths before it works (issue 24, 4): a bad output
fails at once with one line and status 2, before any benchmark, run or file is read.
(``stability`` writes no file.)"""

from __future__ import annotations

import pytest

from experiments.cli import main


def never(*args, **kwargs):
    raise AssertionError("the work started before the output was checked")


def refused(capsys, argv, name):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"parameter '{name}'" in err, err
    return err


def test_bench_json_a_folder_or_under_a_file_fails_before_the_benchmark(tmp_path, monkeypatch,
                                                                        capsys):
    import studies.bench.gel
    monkeypatch.setattr(studies.bench.gel, "main", never)
    assert "existing folder" in refused(capsys, ["bench", "--quick", "--json", str(tmp_path)],
                                        "--json")
    (tmp_path / "file").write_text("")
    assert "is a file" in refused(capsys, ["bench", "--quick", "--json",
                                           str(tmp_path / "file" / "b.json")], "--json")


def test_accuracy_out_a_file_or_under_a_file_fails_before_any_run(tmp_path, monkeypatch, capsys):
    import studies.numerics.accuracy
    monkeypatch.setattr(studies.numerics.accuracy, "study", never)
    (tmp_path / "file").write_text("")
    assert "existing file" in refused(capsys, ["accuracy", "--out", str(tmp_path / "file")],
                                      "--out")
    assert "is a file" in refused(capsys, ["accuracy", "--out", str(tmp_path / "file" / "sub")],
                                  "--out")
    assert (tmp_path / "file").read_text() == ""


def test_analyze_figures_a_file_fails_before_any_run_is_read(tmp_path, monkeypatch, capsys):
    import analysis.report
    monkeypatch.setattr(analysis.report, "candidate_files", never)
    (tmp_path / "file").write_text("")
    assert "is a file" in refused(capsys, ["analyze", str(tmp_path), "--figures",
                                           str(tmp_path / "file")], "--figures")


@pytest.mark.parametrize("force", [[], ["--force"]])
def test_movie_out_a_folder_or_under_a_file_fails_before_the_frames_are_read(
        force, tmp_path, monkeypatch, capsys):
    import analysis.movie
    monkeypatch.setattr(analysis.movie, "movie_frames", never)
    run = tmp_path / "run.nc"
    (tmp_path / "m.gif").mkdir()
    assert "existing folder" in refused(capsys, ["movie", str(run), "--out",
                                                 str(tmp_path / "m.gif")] + force, "out")
    (tmp_path / "file").write_text("")
    assert "is a file" in refused(capsys, ["movie", str(run), "--out",
                                           str(tmp_path / "file" / "m.gif")] + force, "out")
