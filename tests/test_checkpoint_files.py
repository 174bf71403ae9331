"""Checkpoint files: a header and checksum are checked before anything is unpickled; a
checkpoint that names the classes by their modules before issue 41 loads."""

import pickle

import pytest

from chemotaxis.output.checkpoint import (FORMAT, MAGIC, MOVED_CLASSES, CheckpointError,
                                          load_checkpoint, save_checkpoint)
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


#: the classes a checkpoint holds and the module each had before issue 41 moved it
OLD_HOMES = {"World": "chemotaxis.world", "GelSlot": "chemotaxis.world",
             "Contact": "chemotaxis.contact", "RunRecorder": "chemotaxis.recording",
             "FrameRecorder": "chemotaxis.frames", "GelSurface": "chemotaxis.surface_gap",
             "ThreadChooser": "gels.threads"}


def _classes_named(path):
    """``{(module, class)}`` that the pickle of a checkpoint names."""
    import io

    named = set()

    class Recording(pickle.Unpickler):
        def find_class(self, module, name):
            named.add((module, name))
            return super().find_class(*MOVED_CLASSES.get((module, name), (module, name)))

    Recording(io.BytesIO(path.read_bytes()[len(MAGIC):].partition(b"\n")[2])).load()
    return named


def test_a_checkpoint_pickled_under_the_old_module_names_continues_bitwise(tmp_path,
                                                                            monkeypatch):
    """A checkpoint written before issue 41 names the classes by their old modules
    (``chemotaxis.world.World``, ``chemotaxis.recording.RunRecorder``,
    ``gels.threads.ThreadChooser``, ...): it loads (the old module names, the folders'
    names, ``MOVED_CLASSES``) and the run goes on with the same bits."""
    import numpy as np

    from chemotaxis.batch.threads import ThreadChooser
    from chemotaxis.contact import Contact
    from chemotaxis.output.frames import FrameRecorder
    from chemotaxis.output.recording import RunRecorder
    from chemotaxis.output.surface_gap import GelSurface
    from chemotaxis.world import GelSlot, World
    from gels import Gel, GelParams, box_mesh, threads
    from gels.bz import BZChemistry
    from gels.equilibrium import equilibrium_stretch
    from solution_field import SolutionGrid

    params = GelParams()
    gels = []
    for i, x in enumerate((3.0, 7.6)):
        gel = Gel(box_mesh((3, 3, 3)), params, BZChemistry(noise=0.05, seed=i),
                  stretch=equilibrium_stretch(params))
        gel.node_positions = np.ascontiguousarray(gel.node_positions + [x, 3.0, 0.0])
        gel.update_geometry()
        gels.append(gel)
    world = World(gels, SolutionGrid((14, 10, 6), 1.0), Contact(box=(14.0, 10.0, 6.0)),
                  dt=0.02)
    recorder = RunRecorder(world, snapshot_every=0.1, frame_every=0.1)
    for _ in range(10):
        world.step()
        recorder(world)
    world._chooser = ThreadChooser(2)  # what a run on two threads keeps
    world._chooser.record(1.0)

    classes = {cls.__name__: cls for cls in (World, GelSlot, Contact, RunRecorder,
                                             FrameRecorder, GelSurface, ThreadChooser)}
    with monkeypatch.context() as old:  # pickle as the flat layout did
        old.setattr(threads, "ThreadChooser", ThreadChooser, raising=False)
        for name, module in OLD_HOMES.items():
            old.setattr(classes[name], "__module__", module)
        save_checkpoint(tmp_path / "old.checkpoint", world, recorder, {"run": {}})
    assert not hasattr(threads, "ThreadChooser")
    named = _classes_named(tmp_path / "old.checkpoint")
    assert {(module, name) for name, module in OLD_HOMES.items()} <= named
    save_checkpoint(tmp_path / "new.checkpoint", world, recorder, {"run": {}})

    old_world, old_recorder, _ = load_checkpoint(tmp_path / "old.checkpoint")
    new_world, new_recorder, _ = load_checkpoint(tmp_path / "new.checkpoint")
    assert type(old_world) is World and type(old_world.slots[0]) is GelSlot
    assert type(old_world.contact) is Contact and type(old_world._chooser) is ThreadChooser
    assert type(old_recorder) is RunRecorder and type(old_recorder.frames) is FrameRecorder
    assert old_world._chooser.__dict__ == world._chooser.__dict__
    for w, r in ((old_world, old_recorder), (new_world, new_recorder)):
        for _ in range(10):
            w.step()
            r(w)
    assert old_world.time == new_world.time
    for a, b in zip(old_world.gels, new_world.gels):
        assert np.array_equal(a.node_positions, b.node_positions)
        assert np.array_equal(a.chemistry.U, b.chemistry.U)
    assert np.array_equal(old_world.grid.u, new_world.grid.u)
    (old_root, old_groups), (new_root, new_groups) = (old_recorder.datasets({}),
                                                      new_recorder.datasets({}))
    assert old_root.identical(new_root) and old_groups.keys() == new_groups.keys()
    for key in old_groups:
        assert old_groups[key].identical(new_groups[key]), key
