"""``--resume``: only the run that wrote the checkpoint continues; signals stop cleanly."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from chemotaxis.output.checkpoint import checkpoint_path
from experiments.cli import main
from experiments.runs.run import run_scene
from experiments.runs.stopping import RunInterrupted

SCENE = "gel-in-solution"
OVER = ["run.record_every=0.5"]


@pytest.fixture
def interrupted(tmp_path, monkeypatch):
    """A run to t = 3 stopped by SIGINT after step 10 (of dt 0.125), with its checkpoint."""
    from solution_field import SolutionGrid
    out = tmp_path / "k.nc"
    original = SolutionGrid.step
    fired = []  # once: a world step runs two solution stages

    def step(self, dt, step_index=0, **kwargs):
        original(self, dt, step_index=step_index, **kwargs)
        if step_index == 10 and not fired:
            fired.append(step_index)
            signal.raise_signal(signal.SIGINT)

    with monkeypatch.context() as patch:
        patch.setattr(SolutionGrid, "step", step)
        with pytest.raises(RunInterrupted):
            run_scene(SCENE, seed=1, overrides=OVER, t_end=3.0, out=out, checkpoint_every=0.4)
    assert checkpoint_path(out).exists()
    return out


@pytest.mark.parametrize("argv,fragment", [
    (["two-gels"], "scene 'gel-in-solution' -> 'two-gels'"),
    ([SCENE, "--seed", "2"], "seed 1 -> 2"),
    ([SCENE, "--set", "run.dt=0.01"], "run.dt 0.125 -> 0.01"),
    ([SCENE, "--t-end", "0.5"], "the checkpoint's time"),
])
def test_resume_with_another_scene_seed_override_or_an_end_passed_is_refused(
        interrupted, capsys, argv, fragment):
    before = interrupted.read_bytes()
    argv = argv if "--seed" in argv else argv + ["--seed", "1"]
    argv = argv if "--t-end" in argv else argv + ["--t-end", "3"]
    code = main(["run"] + argv + ["--set", OVER[0], "--out", str(interrupted), "--resume",
                                  "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1, err
    assert interrupted.read_bytes() == before and checkpoint_path(interrupted).exists()


def test_resume_to_a_later_end_extends_the_run_and_says_so(interrupted, tmp_path):
    straight, _ = run_scene(SCENE, seed=1, overrides=OVER, t_end=4.0, out=tmp_path / "s.nc")
    resumed, _ = run_scene(SCENE, seed=1, overrides=OVER, t_end=4.0, out=interrupted,
                           checkpoint_every=0.4, resume=True)
    for name in ("mean_u", "centroid", "volume", "budget_residual", "amount_u_in_solution"):
        np.testing.assert_array_equal(resumed[name].values, straight[name].values)
    assert resumed.attrs["t_end_changed"] == "started with t_end = 3, resumed to 4"
    assert resumed.attrs["stop_reason"] == "t_end reached"


def _wait_for(path, proc, limit=120.0):
    """Poll until ``path`` exists (the run has reached a checkpoint) or the run ended."""
    start = time.monotonic()
    while not path.exists() and proc.poll() is None and time.monotonic() - start < limit:
        time.sleep(0.05)
    assert path.exists(), "the run never wrote its checkpoint"


@pytest.mark.parametrize("signum,code,name", [(signal.SIGTERM, 143, "SIGTERM"),
                                              (signal.SIGINT, 130, "SIGINT")])
def test_a_signal_writes_the_partial_file_and_a_checkpoint_and_exits_128_plus(
        tmp_path, signum, code, name):
    out = tmp_path / "sig.nc"
    proc = subprocess.Popen([sys.executable, "-m", "experiments.cli", "run", SCENE, "--t-end",
                             "100000", "--checkpoint-every", "0.2", "--out", str(out),
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    _wait_for(checkpoint_path(out), proc)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert name in err and "--resume" in err and len(err.strip().splitlines()) == 1, err
    with xr.open_dataset(out) as ds:
        assert ds.attrs["stop_reason"].startswith("interrupted") and name in ds.attrs["stop_reason"]
    assert checkpoint_path(out).exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_a_lone_gel_run_stops_on_a_signal_too(tmp_path):
    out = tmp_path / "lone.nc"
    proc = subprocess.Popen([sys.executable, "-m", "experiments.cli", "run", "--t-end",
                             "6000", "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    for line in proc.stderr:  # the first heartbeat line (5 %): the run is stepping
        if "T0 (  5 %)" in line:
            break
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=120)
    assert proc.returncode == 143
    with xr.open_dataset(out) as ds:
        assert "SIGTERM" in ds.attrs["stop_reason"] and ds.attrs["steps"] > 0
