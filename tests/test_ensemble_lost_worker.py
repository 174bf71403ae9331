"""A lost worker costs nothing: a replica whose worker dies is resumed from its checkpoint
on another worker, to the same bits as an undisturbed run (issue 29, item 8).

Replicas are "gel-in-solution" to t = 16 T0 (a few seconds each), checkpointed every
2 T0, on the runner's own local cluster of 2 workers (its nanny restarts a killed one).
The test kills a worker from outside, with SIGKILL, as a pre-emption or an out-of-memory
kill would: the process named by the running replica's status file, and only once it is
a process this test started.
"""

import os
import signal
import threading
import time

import numpy as np
import psutil
import pytest
import xarray as xr

from ensemble_faults import DieWhileWriting
from experiments import provenance
from experiments.cli import main
from experiments.ensembles.runner import LOST_WORKER_ERRORS, read_manifest, run_ensemble
from experiments.ensembles.status import read_statuses
from gel_errors import ParameterError

SCENE = "gel-in-solution"
T_END = 16.0
OPTIONS = ["--set", f"run.t_end={T_END:g}", "--checkpoint-every", "2", "--workers", "2",
           "--quiet"]
VICTIM = 2


def _names():
    return [f"{SCENE}-seed{s:04d}.nc" for s in range(4)]


def _ours(pid: int) -> bool:
    """Whether ``pid`` is a descendant of this test process (a worker it started)."""
    try:
        return any(p.pid == os.getpid() for p in psutil.Process(pid).parents())
    except psutil.Error:
        return False


class WorkerKiller(threading.Thread):
    """SIGKILL the worker running seed ``seed`` once that replica has a checkpoint."""

    def __init__(self, out, seed, timeout=600.0):
        super().__init__(daemon=True)
        self.out, self.seed, self.timeout = out, seed, timeout
        self.killed = None  # (pid, the replica's time by its status file)
        self.done = threading.Event()

    def run(self):
        checkpoint = self.out / f"{SCENE}-seed{self.seed:04d}.nc.checkpoint"
        deadline = time.monotonic() + self.timeout
        while not self.done.is_set() and time.monotonic() < deadline:
            status = read_statuses(self.out, [self.seed]).get(self.seed)
            if (status is not None and checkpoint.exists() and status["t"] < T_END / 2
                    and _ours(status["pid"])):
                os.kill(status["pid"], signal.SIGKILL)
                self.killed = (status["pid"], status["t"])
                return
            time.sleep(0.02)


@pytest.fixture(scope="module")
def undisturbed(tmp_path_factory):
    out = tmp_path_factory.mktemp("calm") / "e"
    assert main(["ensemble", SCENE, "--seeds", "0:4", "--out", str(out)] + OPTIONS) == 0
    return out


def test_a_killed_worker_is_resumed_from_its_checkpoint_to_the_same_bits(undisturbed,
                                                                         tmp_path, capsys):
    out = tmp_path / "killed"
    killer = WorkerKiller(out, VICTIM)
    killer.start()
    try:
        code = main(["ensemble", SCENE, "--seeds", "0:4", "--out", str(out)] + OPTIONS)
    finally:
        killer.done.set()
        killer.join()
    printed = capsys.readouterr().out
    assert killer.killed is not None, "the replica finished before it could be killed"
    assert code == 0, printed
    assert "4/4 done, 0 failed" in printed
    assert f"seed {VICTIM} lost its worker and was resumed 1 time(s)" in printed

    manifest = read_manifest(out)
    entry = manifest["seeds"][str(VICTIM)]
    assert entry["state"] == "done" and entry["resumed"] == 1 and entry["attempt"] == 2
    assert entry["resumed_from_checkpoint"] and entry["pid"] != killer.killed[0]
    [lost] = entry["lost_workers"]
    assert lost["error_type"] in LOST_WORKER_ERRORS and lost["pid"] == killer.killed[0]
    # two segments: the killed worker's up to its last checkpoint, then the resumed one
    first, second = entry["segments"]
    assert first["t_start"] == 0.0 and 0.0 < first["t_end"] == second["t_start"] < T_END
    assert second["t_end"] == T_END
    for s in set(range(4)) - {VICTIM}:
        other = manifest["seeds"][str(s)]
        assert other["state"] == "done" and "resumed" not in other and other["attempt"] == 1
        assert [(g["t_start"], g["t_end"]) for g in other["segments"]] == [(0.0, T_END)]

    for name in _names():  # every replica holds the bits of the undisturbed run
        with xr.open_dataset(out / name) as a, xr.open_dataset(undisturbed / name) as b:
            assert set(a.data_vars) == set(b.data_vars) and len(a.data_vars) > 10
            for var in b.data_vars:
                np.testing.assert_array_equal(a[var].values, b[var].values, err_msg=var)
            np.testing.assert_array_equal(a.time.values, b.time.values)
    assert not list(out.glob("*.nc.checkpoint")) and not list(out.glob(".*.tmp"))


def test_every_replica_records_the_version_and_commit_of_its_segment(undisturbed):
    identity = provenance.code_identity()
    manifest = read_manifest(undisturbed)
    assert manifest["created_by"] == identity  # the runner's own
    for entry in manifest["seeds"].values():
        [segment] = entry["segments"]
        assert segment["version"] == identity["version"]
        assert segment["commit"] == identity["commit"]
        assert segment["t_start"] == 0.0 and segment["t_end"] == T_END
        with xr.open_dataset(undisturbed / entry["file"]) as ds:  # the file says the same
            assert provenance.from_attributes(ds.attrs) == entry["segments"]


def test_a_replica_that_keeps_killing_its_worker_fails_after_max_resumes(tmp_path):
    out = tmp_path / "deadly"
    result = run_ensemble(SCENE, [VICTIM], out, overrides=["run.t_end=2"], workers=1,
                          progress=False, max_resumes=1,
                          replica_setup=DieWhileWriting(VICTIM))  # it dies every attempt
    entry = read_manifest(out)["seeds"][str(VICTIM)]
    assert entry["state"] == "failed" and entry["resumed"] == 1 and entry["attempt"] == 2
    assert len(entry["lost_workers"]) == 2 and entry["error_type"] in LOST_WORKER_ERRORS
    assert "max_resumes = 1" in entry["error"]
    assert result.resumed == {VICTIM: 1} and sorted(result.failed) == [VICTIM]


@pytest.mark.parametrize("bad", [-1, 1.5, True, "3"])
def test_max_resumes_must_be_a_count(bad, tmp_path):
    with pytest.raises(ParameterError, match="max_resumes"):
        run_ensemble(SCENE, "0:2", tmp_path / "x", max_resumes=bad)
    assert not (tmp_path / "x").exists()


def test_the_source_commit_is_the_checkout_head_marked_dirty_by_tracked_changes(tmp_path):
    import subprocess

    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)

    assert provenance.source_commit(tmp_path) is None  # not a checkout
    git("init", "-q")
    git("config", "user.email", "t@example.org")
    git("config", "user.name", "t")
    (tmp_path / "a.py").write_text("x = 1\n")
    git("add", "a.py")
    git("commit", "-q", "-m", "one")
    head = subprocess.run(["git", "-C", str(tmp_path), "rev-parse", "HEAD"], check=True,
                          capture_output=True, text=True).stdout.strip()
    assert provenance.source_commit(tmp_path) == head
    (tmp_path / "untracked.txt").write_text("not code\n")
    assert provenance.source_commit(tmp_path) == head  # untracked files do not count
    (tmp_path / "a.py").write_text("x = 2\n")
    assert provenance.source_commit(tmp_path) == head + "+dirty"
    (tmp_path / "sub").mkdir()
    assert provenance.source_commit(tmp_path / "sub") is None  # inside, not the top
