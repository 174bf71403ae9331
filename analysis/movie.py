"""A movie of a world run: the gels' footprints seen from above over the floor's u.

Each frame shows u in the floor layer of the solution (one colour scale for the whole
movie, so the oscillation shows) and the outline of every gel's footprint, with the time
in the title.  Frames come from the netCDF group ``frames`` when the run recorded them
(``[run] frame_every``: the perimeter of each gel's bottom node layer), otherwise from
the snapshots (``snapshot_u_floor`` and the ``snapshots`` group's node positions, each
gel drawn as the convex hull of its nodes seen from above), which come only every
``snapshot_every`` (100-500 T0).

A run recorded without frames still has its records (every ``record_every``, 1 T0 in the
campaigns): with ``records_every`` (``chemotaxis movie RUN --from-records T``) the frames
are those records, one every ``T`` T0. Each gel is drawn as a square of side
``volume^(1/3)`` about its centroid, turned by its ``orientation``, and filled by its
``mean_v`` on one colour scale for the movie, on a plain floor: a sketch of where the gels
are and when each fires (with frames a few T0 apart, a wave shows as the fill running
from gel to gel), not of their shape or of u in the solution, which the records do not
hold.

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
    u: np.ndarray | None      # None from the records: no field of u, the gels filled instead
    outlines: list
    source: str               # "frames", "snapshots" or "records"
    fill: np.ndarray | None = None   # (frame, gel) each gel's mean_v, from the records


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


def square_outlines(centroid_xy, orientation, side) -> np.ndarray:
    """(frame, gel, 4, 2) corners of squares of ``side`` (frame, gel) about
    ``centroid_xy`` (frame, gel, 2), turned by ``orientation`` (frame, gel) rad,
    counter-clockwise."""
    corners = 0.5 * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    c, s = np.cos(orientation)[..., None], np.sin(orientation)[..., None]
    local = corners[None, None] * np.asarray(side)[..., None, None]
    x = c * local[..., 0] - s * local[..., 1]
    y = s * local[..., 0] + c * local[..., 1]
    return np.stack([x, y], axis=-1) + np.asarray(centroid_xy)[:, :, None, :]


def record_frames(root: xr.Dataset, path: Path, every: float) -> MovieFrames:
    """The frames of the records, one every ``every`` T0 (module docstring)."""
    need = ("centroid", "orientation", "volume", "mean_v")
    missing = [name for name in need if name not in root]
    if missing:
        raise ParameterError("run", str(path), f"a world run file recording {list(need)} "
                             f"(it lacks {missing})")
    t = root["time"].values.astype(float)
    picks = []
    for target in np.arange(t[0], t[-1] + 1e-9, every):
        k = int(np.searchsorted(t, target - 1e-9))
        if k < t.size and (not picks or k != picks[-1]):
            picks.append(k)
    rows = np.asarray(picks, dtype=int)
    xy = root["centroid"].transpose("time", "gel", "axis").values[rows, :, :2].astype(float)
    side = np.cbrt(root["volume"].transpose("time", "gel").values[rows].astype(float))
    turn = root["orientation"].transpose("time", "gel").values[rows].astype(float)
    rings = square_outlines(xy, turn, side)
    shape = root.attrs.get("grid_shape")
    h = float(root.attrs.get("grid_h", 1.0))
    if shape:
        nx, ny = (int(v) for v in str(shape).strip("()[] ").split(",")[:2])
        x, y = np.array([0.0, nx * h]), np.array([0.0, ny * h])
    else:
        x = np.array([np.nanmin(rings[..., 0]) - 1.0, np.nanmax(rings[..., 0]) + 1.0])
        y = np.array([np.nanmin(rings[..., 1]) - 1.0, np.nanmax(rings[..., 1]) + 1.0])
    fill = root["mean_v"].transpose("time", "gel").values[rows].astype(float)
    return MovieFrames(t[rows], x, y, None, [list(frame) for frame in rings], "records", fill)


def movie_frames(path, records_every: float | None = None) -> MovieFrames:
    """Read the frames of a run file (module docstring): from its records, one every
    ``records_every`` T0, when given; bad input raises :class:`ParameterError` naming
    ``run`` (or ``records_every``)."""
    path = Path(path)
    if records_every is not None and not (isinstance(records_every, (int, float))
                                          and math.isfinite(records_every) and records_every > 0):
        raise ParameterError("records_every", records_every, "a time > 0 (T0) between frames")
    if not path.is_file():
        raise ParameterError("run", str(path), "an existing netCDF run file")
    root = _open_group(path, None)
    if records_every is not None:
        return record_frames(root, path, float(records_every))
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


def _scale(values: np.ndarray) -> tuple[float, float]:
    finite = values[np.isfinite(values)]
    low, high = (np.percentile(finite, [0.5, 99.5]) if finite.size else (0.0, 1.0))
    return float(low), float(high if high > low else low + 1e-12)


def _figure(frames: MovieFrames):
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    fig = Figure(figsize=(6.4, 5.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    mesh, norm = None, None
    if frames.u is not None:
        low, high = _scale(frames.u)
        mesh = ax.pcolormesh(frames.x, frames.y, frames.u[0].T, shading="auto",
                             cmap="viridis", vmin=low, vmax=high)
        fig.colorbar(mesh, ax=ax, label="u in the floor layer")
    else:
        norm = Normalize(*_scale(frames.fill))
        fig.colorbar(ScalarMappable(norm, "viridis"), ax=ax, label="mean v of each gel")
        ax.set_facecolor("0.92")
        ax.set_xlim(frames.x[0], frames.x[-1])
        ax.set_ylim(frames.y[0], frames.y[-1])
    patches = []
    outline = {"fill": False, "ec": "w", "lw": 1.5} if mesh is not None else {
        "fill": True, "ec": "k", "lw": 0.6}   # from the records: filled by the gel's v
    for g, ring in enumerate(frames.outlines[0]):
        patch = Polygon(ring if ring.size else np.zeros((1, 2)), closed=True, **outline)
        if mesh is None:
            patch.set_facecolor(_colour(norm, frames.fill[0, g]))
        ax.add_patch(patch)
        patches.append(patch)
    ax.set_aspect("equal")
    ax.set_xlabel("x [L0]")
    ax.set_ylabel("y [L0]")
    return fig, ax, mesh, patches, norm


def _colour(norm, value):
    from matplotlib import colormaps
    return colormaps["viridis"](norm(value)) if np.isfinite(value) else "0.6"


def write_movie(run, out=None, fps: int = FPS, force: bool = False,
                records_every: float | None = None) -> tuple[Path, int, MovieFrames]:
    """Write the movie of ``run`` to ``out`` (default :func:`default_output`); return the
    path, the number of frames written and the frames read (from the records, one every
    ``records_every`` T0, when given).  An existing ``out`` is replaced only with ``force``
    (as ``chemotaxis run`` treats its output)."""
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
    frames = movie_frames(run, records_every)
    n = frames.time.size
    stride = math.ceil(n / GIF_MAX_FRAMES) if out.suffix.lower() == ".gif" else 1
    chosen = range(0, n, stride)
    fig, ax, mesh, patches, norm = _figure(frames)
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
                if mesh is not None:
                    mesh.set_array(frames.u[k].T)
                for g, (patch, ring) in enumerate(zip(patches, frames.outlines[k])):
                    if ring.size:
                        patch.set_xy(ring)
                    if mesh is None:
                        patch.set_facecolor(_colour(norm, frames.fill[k, g]))
                ax.set_title(f"{Path(run).stem}: t = {frames.time[k]:.1f} T0")
                writer.grab_frame()
        os.chmod(tmp, 0o644)
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out, len(chosen), frames
