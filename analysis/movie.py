"""A movie of a world run: the gels' footprints seen from above over the floor's u.

Each frame shows u in the floor layer of the solution (one colour scale for the whole
movie, so the oscillation shows) and the outline of every gel's footprint, with the time
in the title.  Frames come from the netCDF group ``frames`` when the run recorded them
(``[run] frame_every``: the perimeter of each gel's bottom node layer), otherwise from
the snapshots (``snapshot_u_floor`` and the ``snapshots`` group's node positions, each
gel drawn as the convex hull of its nodes seen from above), which come only every
``snapshot_every`` (100-500 T0).

:func:`write_movie` writes an mp4 through ffmpeg when it finds one (:func:`ffmpeg_path`:
``ffmpeg`` on the PATH, else the binary that the ``imageio-ffmpeg`` wheel ships, which
``pip install -e ".[movie]"`` installs) and a GIF through pillow otherwise (or whenever
the output name ends in ``.gif``).  An mp4 is several times smaller than the GIF of the
same frames (``tests/test_movie.py`` measures it).  A GIF holds its
frames in memory, so a GIF of more than ``GIF_MAX_FRAMES`` frames takes every k-th frame.
The file is written under a temporary name and renamed when complete.

Knows nothing about simulations: reads datasets only.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from scipy.spatial import ConvexHull

from analysis.selection import check_figure_folder
from gel_errors import ParameterError

#: frames per second by default
FPS = 10
#: most frames a GIF holds (it keeps them all in memory until written)
GIF_MAX_FRAMES = 500
FORMATS = (".mp4", ".gif")


@dataclass
class MovieFrames:
    """What the movie draws: ``u`` (frame, x, y) on cell centres ``x``, ``y``, and per
    frame one (k, 2) outline per gel."""

    time: np.ndarray
    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    outlines: list
    source: str               # "frames" or "snapshots"


def _open_group(path: Path, group: str | None) -> xr.Dataset | None:
    try:
        with xr.open_dataset(path, group=group) as ds:
            return ds.load()
    except OSError as err:
        if group is None:
            raise ParameterError("run", str(path), f"a readable netCDF run file ({err})") from None
        return None
    except ValueError:
        if group is None:
            raise ParameterError("run", str(path), "a netCDF run file") from None
        return None


def _hull(xy: np.ndarray) -> np.ndarray:
    xy = xy[np.isfinite(xy).all(axis=1)]
    if xy.shape[0] < 3:
        return xy
    return xy[ConvexHull(xy).vertices]


def movie_frames(path) -> MovieFrames:
    """Read the frames of a run file (module docstring); bad input raises
    :class:`ParameterError` naming ``run``."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError("run", str(path), "an existing netCDF run file")
    root = _open_group(path, None)
    frames = _open_group(path, "frames")
    if frames is not None and "u_floor" in frames and frames.sizes.get("frame_time", 0) > 0:
        ox = frames["outline_x"].transpose("frame_time", "gel", "outline_node").values
        oy = frames["outline_y"].transpose("frame_time", "gel", "outline_node").values
        rings = np.stack([ox, oy], axis=-1).astype(float)
        outlines = [[ring[np.isfinite(ring).all(axis=1)] for ring in frame] for frame in rings]
        u = frames["u_floor"].transpose("frame_time", "x", "y").values
        return MovieFrames(frames["frame_time"].values.astype(float), frames["x"].values,
                           frames["y"].values, u.astype(float), outlines, "frames")
    snaps = _open_group(path, "snapshots")
    if "snapshot_u_floor" not in root or snaps is None or "node_positions" not in snaps:
        raise ParameterError("run", str(path), "a world run file with frames (run.frame_every) "
                                 "or snapshots (run.snapshot_every)")
    floor = root["snapshot_u_floor"].transpose("snap_time", "x", "y")
    nodes = snaps["node_positions"].transpose("snap_time", "gel", "node", "axis").values
    outlines = [[_hull(gel[:, :2]) for gel in frame] for frame in nodes]
    return MovieFrames(floor["snap_time"].values.astype(float), floor["x"].values,
                       floor["y"].values, floor.values.astype(float), outlines, "snapshots")


def ffmpeg_path() -> str | None:
    """The ffmpeg to write an mp4 with: ``ffmpeg`` on the PATH, else the one the
    ``imageio-ffmpeg`` package ships (the ``movie`` extra), else None."""
    found = shutil.which("ffmpeg")
    if found is not None:
        return found
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:  # the package without its binary (a platform it has no wheel for)
        return None


def _writer(out: Path, fps: int):
    from matplotlib.animation import FFMpegWriter, PillowWriter
    if out.suffix.lower() == ".gif":
        return PillowWriter(fps=fps), None
    ffmpeg = ffmpeg_path()
    if ffmpeg is None:
        raise ParameterError("out", str(out), "a .gif name: no ffmpeg on the PATH and no "
                             "imageio-ffmpeg (pip install -e \".[movie]\"), so no mp4 can be "
                             "written")
    return FFMpegWriter(fps=fps, codec="h264"), ffmpeg


def default_output(run) -> Path:
    """``RUN.mp4`` beside the run file when an ffmpeg is found (:func:`ffmpeg_path`), else
    ``RUN.gif``."""
    run = Path(run)
    return run.with_suffix(".mp4" if ffmpeg_path() else ".gif")


def _check_fps(fps) -> int:
    if isinstance(fps, bool) or not isinstance(fps, (int, np.integer)) or not 1 <= fps <= 120:
        raise ParameterError("fps", fps, "an integer from 1 to 120 frames per second")
    return int(fps)


def _figure(frames: MovieFrames):
    fig = Figure(figsize=(6.4, 5.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    finite = frames.u[np.isfinite(frames.u)]
    low, high = (np.percentile(finite, [0.5, 99.5]) if finite.size else (0.0, 1.0))
    mesh = ax.pcolormesh(frames.x, frames.y, frames.u[0].T, shading="auto", cmap="viridis",
                         vmin=low, vmax=high if high > low else low + 1e-12)
    fig.colorbar(mesh, ax=ax, label="u in the floor layer")
    patches = []
    for ring in frames.outlines[0]:
        patch = Polygon(ring if ring.size else np.zeros((1, 2)), closed=True, fill=False,
                        ec="w", lw=1.5)
        ax.add_patch(patch)
        patches.append(patch)
    ax.set_aspect("equal")
    ax.set_xlabel("x [L0]")
    ax.set_ylabel("y [L0]")
    return fig, ax, mesh, patches


def write_movie(run, out=None, fps: int = FPS, force: bool = False) -> tuple[Path, int, MovieFrames]:
    """Write the movie of ``run`` to ``out`` (default :func:`default_output`); return the
    path, the number of frames written and the frames read.  An existing ``out`` is
    replaced only with ``force`` (as ``chemotaxis run`` treats its output)."""
    fps = _check_fps(fps)
    out = Path(out) if out is not None else default_output(run)
    if out.suffix.lower() not in FORMATS:
        raise ParameterError("out", str(out), f"a file name ending in one of {list(FORMATS)}")
    if out.is_dir():
        raise ParameterError("out", str(out), "a file name (this is an existing folder)")
    if out.exists() and not force:
        raise ParameterError("out", str(out), "a file that does not exist yet (or --force to "
                             "replace it)")
    check_figure_folder(out.parent, "out", out)  # before the frames are read
    writer, ffmpeg = _writer(out, fps)
    frames = movie_frames(run)
    n = frames.time.size
    stride = math.ceil(n / GIF_MAX_FRAMES) if out.suffix.lower() == ".gif" else 1
    chosen = range(0, n, stride)
    fig, ax, mesh, patches = _figure(frames)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{out.stem}.", suffix=f".tmp{out.suffix}", dir=out.parent)
        os.close(fd)
    except OSError as err:
        raise ParameterError("out", str(out), f"a writable file path ({err.strerror})") from None
    try:
        with rc_context({"animation.ffmpeg_path": ffmpeg} if ffmpeg else {}), \
                writer.saving(fig, tmp, dpi=100):
            for k in chosen:
                mesh.set_array(frames.u[k].T)
                for patch, ring in zip(patches, frames.outlines[k]):
                    if ring.size:
                        patch.set_xy(ring)
                ax.set_title(f"{Path(run).stem}: t = {frames.time[k]:.1f} T0")
                writer.grab_frame()
        os.chmod(tmp, 0o644)
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out, len(chosen), frames
