"""Checkpoint files: a header and checksum are checked before anything is unpickled."""

import pickle

import pytest

from chemotaxis.output.checkpoint import (FORMAT, MAGIC, CheckpointError, load_checkpoint,
                                          save_checkpoint)
from experiments.cli import main


class _Trap:
    """Unpickling this runs code: it creates the file named ``path``."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def _good(path):
    save_checkpoint(path, world="w", recorder="r", meta={"run": {}})
    return path.read_bytes()


def _cases(tmp_path):
    good = _good(tmp_path / "good.checkpoint")
    header, _, payload = good[len(MAGIC):].partition(b"\n")
    trap = pickle.dumps({"format": FORMAT, "world": _Trap(tmp_path / "ran"), "recorder": None,
                         "meta": {}})
    return {
        "empty": (b"", "is empty"),
        "random": (bytes(range(256)) * 4, "does not start with the checkpoint header"),
        "old pickle": (trap, "does not start with the checkpoint header"),
        "truncated": (good[:-10], "truncated"),
        "damaged": (good[:-1] + bytes([good[-1] ^ 1]), "fails its checksum"),
        "older format": (MAGIC + header.replace(f"format {FORMAT}".encode(), b"format 2")
                         + b"\n" + payload, f"format 2, expected {FORMAT}"),
        "bad header": (MAGIC + b"nonsense\n" + payload, "damaged header"),
    }


def test_a_saved_checkpoint_loads_back(tmp_path):
    _good(tmp_path / "c.checkpoint")
    assert load_checkpoint(tmp_path / "c.checkpoint") == ("w", "r", {"run": {}})


@pytest.mark.parametrize("case", ["empty", "random", "old pickle", "truncated", "damaged",
                                  "older format", "bad header"])
def test_a_file_that_is_not_a_checkpoint_is_refused_before_unpickling(tmp_path, case):
    data, fragment = _cases(tmp_path)[case]
    path = tmp_path / "x.checkpoint"
    path.write_bytes(data)
    with pytest.raises(CheckpointError, match=fragment):
        load_checkpoint(path)
    assert not (tmp_path / "ran").exists()


def test_resume_from_a_bad_checkpoint_is_one_line_exit_2(tmp_path, capsys):
    out = tmp_path / "r.nc"
    (tmp_path / "r.nc.checkpoint").write_bytes(b"\x80\x04junk")
    code = main(["run", "gel-in-solution", "--t-end", "1", "--out", str(out), "--resume",
                 "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "checkpoint" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
