"""Ensemble guards: one runner per folder, a scheduler that answers, numba's thread count."""

import subprocess
import sys
import textwrap

import pytest

import experiments.ensembles.runner as ensemble
import experiments.ensembles.cluster as ensemble_cluster
from experiments.cli import main
from experiments.files import folder_lock
from gel_errors import ParameterError

SCENE = "gel-in-solution"


def test_a_second_runner_on_a_locked_folder_exits_2_naming_the_holder(tmp_path, capsys):
    import os
    out = tmp_path / "ens"
    out.mkdir()
    with folder_lock(out):
        with pytest.raises(ParameterError, match=f"locked by pid {os.getpid()} on "):
            ensemble.run_ensemble(SCENE, "0:2", out, t_end=0.1, progress=False)
        code = main(["ensemble", SCENE, "--seeds", "0:2", "--out", str(out), "--t-end", "0.1",
                     "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "locked by pid" in err and len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in out.iterdir()) == [".lock"]


@pytest.mark.parametrize("address,fragment", [("nonsense", "tcp://host:8786"),
                                              ("tcp://127.0.0.1:1", "answers within 1 s")])
def test_a_bogus_scheduler_is_one_line_exit_2_and_makes_no_folder(tmp_path, capsys, monkeypatch,
                                                                  address, fragment):
    monkeypatch.setattr(ensemble_cluster, "CONNECT_TIMEOUT_S", 1.0)
    out = tmp_path / "ens"
    code = main(["ensemble", SCENE, "--seeds", "0:2", "--out", str(out), "--scheduler", address,
                 "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and fragment in err and "'scheduler'" in err, err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


def test_ensemble_refuses_a_run_of_no_steps_before_starting_workers(tmp_path, capsys):
    code = main(["ensemble", SCENE, "--seeds", "0:2", "--out", str(tmp_path / "e"),
                 "--t-end", "-5", "--quiet"])
    assert code == 2 and "'run.t_end'" in capsys.readouterr().err
    assert not (tmp_path / "e").exists()


ALIGN = textwrap.dedent("""
    import os, sys
    os.environ.pop("NUMBA_NUM_THREADS", None)
    import numba
    from numba.core import config
    # what a dask worker's env= does once the main module has imported numba
    os.environ["NUMBA_NUM_THREADS"] = str(config.NUMBA_NUM_THREADS + 1)
    numba.get_num_threads()                      # the thread pool is launched
    if sys.argv[1] == "align":
        from experiments.ensembles.runner import align_numba_environment
        align_numba_environment()
    config.reload_config()                       # what numba's compiler does on a cache miss
    print("compiled fine")
""")


@pytest.mark.parametrize("mode,ok", [("align", True), ("plain", False)])
def test_a_worker_environment_aligned_with_numba_survives_a_compile(mode, ok):
    res = subprocess.run([sys.executable, "-c", ALIGN, mode], capture_output=True, text=True)
    assert (res.returncode == 0) == ok, res.stderr
    if not ok:  # the failure the alignment prevents
        assert "Cannot set NUMBA_NUM_THREADS" in res.stderr


COLD = textwrap.dedent("""
    import sys
    import experiments.ensembles.cluster as ensemble_cluster
    from experiments.cli import main
    ensemble_cluster.warm_numba_cache = lambda *args, **kwargs: None   # the workers compile
    if __name__ == "__main__":
        sys.exit(main(["ensemble", "gel-in-solution", "--seeds", "0:2", "--out", sys.argv[1],
                       "--workers", "2", "--quiet", "--t-end", "0.1"]))
""")


@pytest.mark.slow
def test_ensemble_workers_compiling_into_an_empty_numba_cache_all_finish(tmp_path):
    import json
    import os
    script = tmp_path / "cold.py"
    script.write_text(COLD)
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_NUM_THREADS"}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "empty-cache")
    res = subprocess.run([sys.executable, str(script), str(tmp_path / "out")], env=env,
                         capture_output=True, text=True, timeout=900)
    states = {k: v["state"] for k, v in
              json.loads((tmp_path / "out" / "manifest.json").read_text())["seeds"].items()}
    assert res.returncode == 0 and states == {"0": "done", "1": "done"}, res.stdout + res.stderr
