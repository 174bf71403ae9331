"""``chemotaxis movie``: frames recorded with run.frame_every, drawn as a GIF without ffmpeg
and as an mp4 through the ffmpeg of imageio-ffmpeg when none is on the PATH; a movie of a
run without frames drawn from its records (``--from-records``)."""

import shutil
import sys

import numpy as np
import pytest
import xarray as xr
from PIL import Image

from analysis.movie import movie_frames
from analysis.synthetic import rotating_assembly, run_dataset
from chemotaxis.output import write_dataset
from experiments.cli import main
from experiments.runs.run import run_scene
from experiments.scenes.world import build_world
from gel_errors import ParameterError


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """Two BZ gels for 20 T0: frames every 2 T0, snapshots every 10 T0."""
    out = tmp_path_factory.mktemp("movie") / "two.nc"
    run_scene("two-gels", t_end=20.0, out=out,
              overrides=["run.frame_every=2.0", "run.snapshot_every=10.0"])
    return out


def _hide_path_ffmpeg(monkeypatch):
    real = shutil.which
    monkeypatch.setattr(shutil, "which", lambda name, *a, **k: None if name == "ffmpeg"
                        else real(name, *a, **k))


@pytest.fixture
def no_ffmpeg(monkeypatch):
    """Neither an ffmpeg on the PATH nor the imageio-ffmpeg package."""
    _hide_path_ffmpeg(monkeypatch)
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)   # its import then fails


def test_without_ffmpeg_on_the_path_the_mp4_uses_imageio_ffmpegs_and_is_smaller_than_the_gif(
        tiny_run, tmp_path, monkeypatch, capsys):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    _hide_path_ffmpeg(monkeypatch)
    run = tmp_path / tiny_run.name
    shutil.copy(tiny_run, run)
    assert main(["movie", str(run), "--fps", "5"]) == 0      # the default is then an mp4
    mp4 = run.with_suffix(".mp4")
    assert imageio_ffmpeg.count_frames_and_secs(str(mp4)) == (11, 2.2)   # 11 frames at 5 fps
    assert main(["movie", str(run), "--fps", "5", "--out", str(tmp_path / "two.gif")]) == 0
    # the same frames: the GIF is measured 5.9 times the mp4's size; at least 3 times
    assert (tmp_path / "two.gif").stat().st_size > 3 * mp4.stat().st_size
    assert sorted(p.name for p in tmp_path.iterdir()) == ["two.gif", "two.mp4", "two.nc"]


def test_frames_group_holds_floor_u_and_footprints_on_its_own_cadence(tiny_run):
    frames = xr.open_dataset(tiny_run, group="frames")
    np.testing.assert_allclose(frames["frame_time"].values, np.arange(0.0, 21.0, 2.0))
    assert frames["u_floor"].dtype == np.float32
    for name, var in {**frames.data_vars, **frames.coords}.items():   # CF units, as the root's
        if name != "gel":
            assert var.attrs.get("units") == "1" and var.attrs.get("long_name"), (name, var.attrs)
    assert frames["u_floor"].shape[1:] == (44, 30)
    x = frames["outline_x"].values
    assert x.shape[:2] == (11, 2) and np.isfinite(x).all()
    # the footprint of gel 0 lies left of gel 1's (16 L0 apart in the scene)
    assert np.nanmax(x[:, 0]) < np.nanmin(x[:, 1])
    # the outline is the perimeter in order (counter-clockwise): its shoelace area is the
    # area of the nearly square footprint, which an unordered ring would not give
    y = frames["outline_y"].values
    ring_x, ring_y = x[-1, 0], y[-1, 0]
    area = 0.5 * np.sum(ring_x * np.roll(ring_y, -1) - np.roll(ring_x, -1) * ring_y)
    box = np.ptp(ring_x) * np.ptp(ring_y)
    assert 0.95 * box < area <= box


def test_movie_without_ffmpeg_is_a_gif_with_one_image_per_frame(tiny_run, tmp_path, no_ffmpeg, capsys):
    run = tmp_path / tiny_run.name
    shutil.copy(tiny_run, run)
    assert main(["movie", str(run), "--fps", "5"]) == 0
    gif = run.with_suffix(".gif")
    assert gif.stat().st_size > 0
    assert Image.open(gif).n_frames == 11
    assert "11 frames" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["two.gif", "two.nc"]   # no temporary left
    # a second movie onto the same file is refused unless --force, and the file stays
    before = gif.read_bytes()
    assert main(["movie", str(run), "--fps", "5"]) == 2
    assert "--force" in capsys.readouterr().err and gif.read_bytes() == before
    assert main(["movie", str(run), "--fps", "2", "--force"]) == 0
    assert gif.read_bytes() != before


def test_movie_falls_back_to_snapshots_without_frames(tiny_run, tmp_path):
    root = xr.open_dataset(tiny_run).load()
    snaps = xr.open_dataset(tiny_run, group="snapshots").load()
    path = write_dataset(root, tmp_path / "old.nc", {"snapshots": snaps})
    frames = movie_frames(path)
    assert frames.source == "snapshots"
    np.testing.assert_allclose(frames.time, [0.0, 10.0, 20.0])
    assert all(len(ring) >= 4 for ring in frames.outlines[0])   # convex hull of each gel


@pytest.mark.parametrize("case", ["not_netcdf", "no_frames", "unwritable", "mp4_without_ffmpeg",
                                  "bad_fps"])
def test_bad_movie_input_prints_one_line_and_exits_2(case, tiny_run, tmp_path, no_ffmpeg, capsys):
    run, extra = str(tiny_run), []
    if case == "not_netcdf":
        (tmp_path / "text.nc").write_text("not a netCDF file\n")
        run = str(tmp_path / "text.nc")
    elif case == "no_frames":
        run = str(tmp_path / "synthetic.nc")
        rotating_assembly(0.0, t_end=10.0).to_netcdf(run)
    elif case == "unwritable":
        (tmp_path / "file").write_text("")
        extra = ["--out", str(tmp_path / "file" / "movie.gif")]
    elif case == "mp4_without_ffmpeg":
        extra = ["--out", str(tmp_path / "movie.mp4")]
    else:
        extra = ["--fps", "0"]
    assert main(["movie", run] + extra) == 2
    err = capsys.readouterr().err
    assert err.startswith("chemotaxis: bad input:") and err.count("\n") == 1
    assert not list(tmp_path.glob("*.gif")) and not list(tmp_path.glob("*.mp4"))


@pytest.mark.parametrize("value", [0.0, -2.0, float("inf"), "often", True])
def test_frame_every_must_be_a_finite_positive_time(value):
    scene = {"box": {"size": [20.0, 12.0, 6.0]}, "gels": [{"position": [10.0, 6.0]}],
             "run": {"frame_every": value}}
    with pytest.raises(ParameterError, match="run.frame_every"):
        build_world(scene)


def test_a_movie_from_the_records_draws_each_gel_as_a_square_of_its_volume_filled_by_its_v(
        tmp_path):
    t = np.arange(0.0, 31.0, 1.0)                       # records every 1 T0, to t = 30
    xy = np.zeros((t.size, 2, 2))
    xy[:, 0] = [20.0, 10.0]
    xy[:, 1, 0] = 40.0 + 0.1 * t                        # gel 1 slides along x
    xy[:, 1, 1] = 10.0
    turn = np.stack([np.full(t.size, np.pi / 4), np.zeros(t.size)], axis=1)
    v = np.stack([0.1 + 0.001 * t, 0.2 + 0.0 * t], axis=1)
    ds = run_dataset(t, xy, orientation=turn, mean_v=v, volume=np.array([1000.0, 512.0]))
    ds.attrs["grid_shape"] = "(60, 20, 10)"
    path = tmp_path / "records.nc"
    ds.to_netcdf(path)
    frames = movie_frames(path, records_every=7.5)
    assert frames.source == "records" and frames.u is None
    # the record at or after each of 0, 7.5, 15, 22.5, 30
    np.testing.assert_allclose(frames.time, [0.0, 8.0, 15.0, 23.0, 30.0])
    np.testing.assert_allclose(frames.fill[:, 0], 0.1 + 0.001 * frames.time)
    # gel 0: side 10 turned by pi/4, so its corners lie 5 sqrt(2) from the centre on the axes
    square = frames.outlines[0][0]
    np.testing.assert_allclose(square, [[20.0, 10.0 - 50 ** 0.5], [20.0 + 50 ** 0.5, 10.0],
                                        [20.0, 10.0 + 50 ** 0.5], [20.0 - 50 ** 0.5, 10.0]],
                               atol=1e-12)
    # gel 1: side 8, unturned, moved with its centroid; the floor from the grid's shape
    np.testing.assert_allclose(frames.outlines[-1][1][0], [40.0 + 3.0 - 4.0, 6.0])
    assert list(frames.x) == [0.0, 60.0] and list(frames.y) == [0.0, 20.0]


def test_the_command_writes_a_gif_from_the_records_and_refuses_a_bad_interval(
        tiny_run, tmp_path, no_ffmpeg, capsys):
    gif = tmp_path / "records.gif"
    assert main(["movie", str(tiny_run), "--from-records", "5", "--out", str(gif)]) == 0
    assert Image.open(gif).n_frames == 5 and "5 frames (records" in capsys.readouterr().out
    for bad in ("0", "nan", "-1"):
        assert main(["movie", str(tiny_run), "--from-records", bad, "--out",
                     str(tmp_path / "bad.gif")]) == 2
        err = capsys.readouterr().err
        assert "records_every" in err and "a time > 0" in err
    bare = tmp_path / "bare.nc"
    rotating_assembly(0.0, t_end=10.0).drop_vars("mean_v").to_netcdf(bare)
    with pytest.raises(ParameterError, match="lacks \\['mean_v'\\]"):
        movie_frames(bare, records_every=1.0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bare.nc", "records.gif"]
