"""Running replicas' status files: written while a replica runs, gone when it ends, shown on
the ensemble's progress line, and cleared when a runner starts."""

import io
import json
from collections import Counter

import experiments.ensembles.runner as ensemble
import experiments.ensembles.progress as ensemble_progress
import experiments.ensembles.replica as ensemble_replica
from experiments.ensembles.status import (StatusWriter, clear_statuses, read_statuses,
                                        running_text, status_dir, status_path)


class _Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_the_writer_writes_atomically_at_most_once_per_interval_and_removes_its_file(tmp_path):
    clock = _Clock()
    path = status_path(tmp_path, 3)
    with StatusWriter(path, 3, min_interval=1.0, clock=clock) as writer:
        writer(0.0, 10000.0)
        first = json.loads(path.read_text())
        assert first["seed"] == 3 and first["t"] == 0.0 and first["t_end"] == 10000.0
        assert first["pid"] > 0 and first["wall_s"] == 0.0
        clock.now = 0.5
        writer(1200.0, 10000.0)  # too soon: not written
        assert json.loads(path.read_text())["t"] == 0.0
        clock.now = 1.5
        writer(2400.0, 10000.0)
        status = json.loads(path.read_text())
        assert status["t"] == 2400.0 and status["wall_s"] == 1.5
        assert [p.name for p in status_dir(tmp_path).iterdir()] == ["seed0003.json"]  # no .tmp
    assert not path.exists()


def test_a_replica_task_writes_its_status_while_running_and_removes_it_when_done(tmp_path,
                                                                                 monkeypatch):
    import experiments.runs.run as run_module

    seen = []
    real = run_module.run_scene

    def watching(*args, observer=None, **kwargs):
        def spy(t, t_end):
            observer(t, t_end)
            seen.append(read_statuses(tmp_path))
        return real(*args, observer=spy, **kwargs)

    monkeypatch.setattr(run_module, "run_scene", watching)
    out = tmp_path / "gel-in-solution-seed0005.nc"
    entry = ensemble_replica.run_replica("gel-in-solution", 5, [], str(out), 2.0)
    assert entry["state"] == "done" and out.is_file()
    assert seen and all(list(s) == [5] for s in seen)
    assert seen[0][5]["t_end"] == 2.0 and seen[0][5]["t"] <= 1.0
    assert not status_path(tmp_path, 5).exists()


def test_a_failing_replica_removes_its_status_too(tmp_path, monkeypatch):
    import experiments.runs.run as run_module

    def crashing(*args, observer=None, **kwargs):
        observer(1.0, 8.0)
        assert status_path(tmp_path, 1).is_file()
        raise RuntimeError("the replica broke")

    monkeypatch.setattr(run_module, "run_scene", crashing)
    out = tmp_path / "gel-in-solution-seed0001.nc"
    entry = ensemble_replica.run_replica("gel-in-solution", 1, [], str(out), 8.0)
    assert entry["state"] == "failed" and "the replica broke" in entry["error"]
    assert not status_path(tmp_path, 1).exists()


def _write(folder, seed, t, t_end):
    StatusWriter(status_path(folder, seed), seed).write(t, t_end)


def test_the_progress_line_names_each_running_replicas_simulated_time(tmp_path):
    _write(tmp_path, 3, 2400.0, 10000.0)
    _write(tmp_path, 4, 2310.0, 10000.0)
    _write(tmp_path, 9, 50.0, 10000.0)  # not in flight: ignored
    (status_dir(tmp_path) / ".seed0007.json.abc.tmp").write_text("{half")
    (status_dir(tmp_path) / "seed0008.json").write_text("{half")  # unreadable: ignored
    running = read_statuses(tmp_path, [3, 4, 7, 8])
    assert sorted(running) == [3, 4]
    stream = io.StringIO()
    bar = ensemble_progress.ProgressLine(10, True, stream=stream)
    bar(Counter(done=1, running=2), Counter(), running=running)
    line = stream.getvalue()
    assert "1/10 done, 0 failed, 2 running" in line
    assert "seed 3 t=2400/10000, seed 4 t=2310/10000" in line
    assert running_text({s: {"t": 1.0, "t_end": 4.0} for s in range(8)}, shown=2) == \
        "seed 0 t=1.00/4, seed 1 t=1.00/4, +6 more"


def test_off_a_terminal_polls_print_a_line_per_five_percent_of_the_work_only():
    stream = io.StringIO()
    bar = ensemble_progress.ProgressLine(2, True, stream=stream)
    counts = Counter(running=2)
    for k in range(101):  # each poll: both replicas at k % of their run
        t = 100.0 * k
        bar(counts, Counter(), running={0: {"t": t, "t_end": 10000.0},
                                        1: {"t": t, "t_end": 10000.0}})
    lines = stream.getvalue().splitlines()
    assert len(lines) == 20 and "seed 0 t=500/10000" in lines[0]
    bar(Counter(done=1, running=1), Counter(), "seed 0 done", {})
    assert stream.getvalue().splitlines()[-1].endswith("(seed 0 done)")


def test_stale_status_files_are_cleared_when_a_runner_starts(tmp_path):
    out = tmp_path / "ens"
    _write(out, 0, 7.0, 8.0)  # left by a killed runner's replica
    (status_dir(out) / ".seed0001.json.x.tmp").write_text("")
    result = ensemble.run_ensemble("gel-in-solution", "0:1", out, t_end=0.2, workers=1,
                                   progress=False)
    assert result.state(0) == "done"
    assert not status_dir(out).exists()


def test_clearing_a_folder_without_statuses_touches_nothing(tmp_path):
    clear_statuses(tmp_path)
    assert list(tmp_path.iterdir()) == []
