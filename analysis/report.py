"""Analysis of one or many run files: classify every replica, tabulate, draw figures.

:func:`analyze` backs ``chemotaxis analyze PATH...``.  A path may be a netCDF file
(one replica, or an ensemble with a ``seed`` dimension) or a folder, whose ``*.nc``
files are taken in sorted order (hidden and temporary files are skipped, so a file
still being written is never read).  Only finished runs count: replicas an ensemble
manifest does not mark done, unreadable files and runs stopped early are left out,
each with its reason, and the text says how many (:mod:`analysis.selection`).
Per-replica figures (trajectories, Theta(t), v(t) over the last periods, frequency and
phase behind gel 0 against time in sliding windows when the gels oscillate, the floor
snapshot when present, and for runs of several gels with snapshots of the gels the top
views at early, middle and late times) are written next to each file as
``<stem>[_seed<N>]_<kind>.png``; the ensemble figures (outcome bars, frequency
histogram) as ``analysis_outcomes.png`` and ``analysis_frequency.png`` in the folder
of the first file, or all of them in ``out_dir`` if given.

Runs of four gels also get the ring table (:mod:`analysis.ring`) and, with recorded
surface gaps, the assembly rule for breathing gels and its outcome table
(:mod:`analysis.assembly`, :mod:`analysis.campaign`); runs of more gels
with recorded surface gaps get the clusters of breathing gels against time and the
pinwheels per run (:mod:`analysis.breathing`).  Runs of two or more gels but not four, with
recorded gaps, also get the N-gel rule read per cycle (:mod:`analysis.many_gels`): the
cluster sizes and distances from the box centre window by window, the rings of four and
their verdicts, and the pinwheels per run.

Runs of the thermal gel with filaments (datasets with ``tip_height`` and
``temperature``) are not assemblies: each gets a line with its cycle
(:func:`analysis.homeostat.cycle_summary`) and the figure ``<stem>_homeostat.png``
instead, and they stay out of the outcome table.

Knows nothing about simulations: reads datasets only.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import xarray as xr

from gel_errors import ParameterError
from analysis.many_gel_figures import has_gel_snapshots, plot_top_views
from analysis.outcomes import ReplicaOutcome, classify, ensemble_outcomes
from analysis.plots import (plot_floor_snapshot, plot_frequency_histogram, plot_frequency_time,
                            plot_outcomes, plot_phase_time, plot_rotation_angle,
                            plot_trajectories, plot_v)
from analysis.selection import candidate_files, check_figure_folder, left_out_text, open_result
from analysis.sliding import sliding_oscillation
from analysis.statistics import format_table, outcome_table


def _replica_figures(ds: xr.Dataset, source: Path, stem: str, folder: Path) -> list[Path]:
    written = []
    for kind, draw in (("trajectories", plot_trajectories), ("rotation", plot_rotation_angle),
                       ("v", plot_v)):
        target = folder / f"{stem}_{kind}.png"
        try:
            draw(ds, target)
        except ValueError:        # e.g. a single gel has no rotation, no mean_v recorded
            continue
        written.append(target)
    try:
        sliding = sliding_oscillation(ds)
    except ValueError:            # no gel oscillates, or the run is shorter than a window
        sliding = None
    if sliding is not None:
        for kind, draw in (("frequency_time", plot_frequency_time), ("phase_time", plot_phase_time)):
            target = folder / f"{stem}_{kind}.png"
            draw(ds, target, sliding=sliding)
            written.append(target)
    target = folder / f"{stem}_snapshot.png"
    if plot_floor_snapshot(source, target, run=ds) is not None:
        written.append(target)
    if ds.sizes.get("gel", 1) >= 2 and has_gel_snapshots(source):
        target = folder / f"{stem}_top_views.png"
        plot_top_views(source, target)
        written.append(target)
    return written


def is_homeostat(ds: xr.Dataset) -> bool:
    """A thermal-gel run (tip height and temperature recorded)."""
    return "tip_height" in ds and "temperature" in ds


def _homeostat_line(ds: xr.Dataset, label: str) -> str:
    from analysis.homeostat import cycle_summary
    s = cycle_summary(ds)
    if s["n_cycles"] == 0:
        return f"{label}: no complete cycle (the tips never crossed the plane twice upwards)"
    return (f"{label}: {s['n_cycles']} cycles, last period {s['period']:.2f} T0, T "
            f"{s['temperature_min']:.2f}-{s['temperature_max']:.2f} K, tip amplitude "
            f"{s['tip_amplitude']:.3f} L0, {'converged' if s['converged'] else 'not converged'} "
            f"(last two cycles differ by {s['change']:.1e})")


def _ring_text(runs, figure_paths=None, out_dir=None) -> str:
    """The ring table and its statistics when every run holds four gels (the square); with
    ``figure_paths`` (a list to extend) also the rings' R and angle against time.
    ``runs``: the (path, dataset) pairs analyze already opened."""
    from analysis.ring import (outcomes_over_time, plot_rings, ring_statistics, ring_summary,
                               ring_table)
    if not runs or any("seed" in ds.dims or ds.sizes.get("gel") != 4 for _, ds in runs):
        return ""
    labels = [path.stem for path, _ in runs]
    datasets = [ds for _, ds in runs]
    if figure_paths is not None:
        folder = Path(out_dir) if out_dir is not None else Path(runs[0][0]).parent
        figure_paths.append(plot_rings(datasets, labels, folder / "rings_over_time.png"))
    summaries = [ring_summary(ds) for ds in datasets]
    text = ring_table(summaries, labels) + "\n" + ring_statistics(summaries)
    t_end = min(float(ds.time.values[-1]) for ds in datasets)
    if t_end >= 4000.0:   # long runs: the counts against time, every 2000 T0
        from analysis.ring_timeline import (final_statistics, plot_timeline, timeline_table,
                                            timelines)
        text += "\nring outcomes of the runs cut at t_end\n" + outcomes_over_time(
            datasets, np.arange(2000.0, t_end + 1.0, 2000.0))
        states = timelines(datasets)   # every window's ring summary, once
        text += ("\n" + timeline_table(datasets, labels, computed=states) + "\n"
                 + final_statistics(datasets))
        if figure_paths is not None:
            figure_paths.append(plot_timeline(datasets, labels, folder / "ring_timeline.png",
                                              computed=states))
    return text


def _assembly_text(runs) -> str:
    """The assembly rule for breathing gels (:mod:`analysis.assembly`) and its outcome table
    (:func:`analysis.campaign.summary_text`) when every run holds four gels and recorded
    surface gaps; every line starts with ``assembly``."""
    from analysis.campaign import seed_result, summary_text
    if not runs or any("seed" in ds.dims or ds.sizes.get("gel") != 4
                       or "surface_gap" not in ds.variables for _, ds in runs):
        return ""
    results = []
    lines = [f"assembly {'replica':<36} {'class':<18} {'before':<18} {'cycles':>6} "
             f"{'touched':>7} {'worst':>5} {'turn':>7} {'blocks':>6} {'chir':>4} {'wave':>11}"]
    for k, (path, ds) in enumerate(runs):
        try:
            seed = int(ds.attrs.get("seed", k))
        except (TypeError, ValueError):
            seed = k
        r = seed_result(seed, ds)
        results.append(r)
        v = r.end
        lines.append(f"assembly {path.stem:<36} {v.cls:<18} "
                     f"{(r.before.cls if r.before else '-'):<18} {v.n_cycles:>6d} "
                     f"{v.cycle_touch:>7.2f} {v.worst_approach:>5.2f} {v.turn:>+7.3f} "
                     f"{v.same_sign:>4d}/{len(v.blocks):<1d} {v.chirality:>4} {v.wave:>11}")
    lines.append("assembly rule of issue 29 (analysis.assembly): every neighbour pair within "
                 "1 L0 at least once in >= 80 % of the cycles of the last 1000 T0; pinwheel "
                 "> 0.25 rad in 2000 T0 with >= 7 of 8 blocks one way, still < 0.05 rad")
    lines += ["assembly " + line for line in summary_text(results).splitlines() if line]
    return "\n".join(lines)


def _breathing_text(runs) -> str:
    """Clusters over time and pinwheels per run (:mod:`analysis.breathing`) when every run
    holds more than four gels and recorded surface gaps (eight-row, sixteen-colony)."""
    from analysis.breathing import clusters_over_time, pinwheels_per_run
    if not runs or any("seed" in ds.dims or ds.sizes.get("gel", 0) <= 4
                       or "surface_gap" not in ds.variables for _, ds in runs):
        return ""
    labels = [path.stem for path, _ in runs]
    datasets = [ds for _, ds in runs]
    return clusters_over_time(datasets, labels) + "\n" + pinwheels_per_run(datasets, labels)


def _many_gel_text(runs) -> str:
    """The N-gel rule (:mod:`analysis.many_gels`): the cluster timeline, the rings of four
    and the pinwheels per run, when every run holds two or more gels but not four (the row,
    the colony) and recorded surface gaps; every line starts with ``n-gel``."""
    from analysis.many_gels import classify_clusters, clusters_text
    if not runs or any("seed" in ds.dims or ds.sizes.get("gel", 0) in (0, 1, 4)
                       or "surface_gap" not in ds.variables for _, ds in runs):
        return ""
    return clusters_text([classify_clusters(ds, label=path.stem) for path, ds in runs])


def _regime_maps(paths, out_dir, figures) -> tuple[str, list[Path]]:
    """The regime-map table and figure of every folder in ``paths`` holding ``map_*.json``."""
    from analysis.regime_map import load_points, map_table, plot_map
    texts, figure_paths = [], []
    if isinstance(paths, (str, Path)):
        paths = [paths]
    for folder in (Path(p) for p in paths):
        points = load_points(folder) if folder.is_dir() else []
        if not points:
            continue
        texts.append(map_table(points))
        if figures:
            target = (Path(out_dir) if out_dir is not None else folder) / "regime_map.png"
            figure_paths.append(plot_map(points, target))
    return "\n".join(texts), figure_paths


def analyze(paths, *, out_dir=None, figures: bool = True, echo: bool = True,
            **classify_options) -> tuple[str, list[Path]]:
    """Classify every replica in ``paths``; return (table text, figure paths).

    ``classify_options`` go to :func:`analysis.outcomes.classify` (``gel_size``,
    ``contact_factor``, ``omega_threshold``, ``late_fraction``, ...).  With ``echo``
    the table is also printed.
    """
    if figures and out_dir is not None:
        check_figure_folder(out_dir)
    files, left_out = candidate_files(paths)
    total = len(files) + len(left_out)
    outcomes: list[ReplicaOutcome] = []
    figure_paths: list[Path] = []
    homeostat_lines: list[str] = []
    opened: list[tuple[Path, xr.Dataset]] = []   # (path, dataset) of every run used
    for path in files:
        ds, why = open_result(path)
        if ds is None:
            left_out.append((path, why))
            if echo:
                print(f"analyze: skipping {path}: {why}", file=sys.stderr)
            continue
        opened.append((path, ds))
        folder = Path(out_dir) if out_dir is not None else path.parent
        if figures and out_dir is None:
            check_figure_folder(folder)
        if is_homeostat(ds):
            homeostat_lines.append(_homeostat_line(ds, path.stem))
            if figures:
                from analysis.plots import plot_homeostat
                target = folder / f"{path.stem}_homeostat.png"
                plot_homeostat(ds, target, title=path.stem)
                figure_paths.append(target)
            continue
        if "seed" in ds.dims:
            replica_outcomes = ensemble_outcomes(ds, **classify_options)
            for i, outcome in enumerate(replica_outcomes):
                stem = f"{path.stem}_seed{outcome.seed if outcome.seed is not None else i}"
                outcome.label = stem
                if figures:
                    figure_paths += _replica_figures(ds.isel(seed=i), path, stem, folder)
            outcomes += replica_outcomes
        else:
            outcomes.append(classify(ds, label=path.stem, **classify_options))
            if figures:
                figure_paths += _replica_figures(ds, path, path.stem, folder)
    note = left_out_text(left_out, total)
    map_text, map_figures = _regime_maps(paths, out_dir, figures)
    figure_paths += map_figures
    if not opened and map_text:
        if echo:
            print(map_text)
        return map_text, figure_paths
    if not opened:
        raise ParameterError("paths", str(paths), "at least one finished netCDF run ("
                                 + (" ".join(note.split()) or "none found") + ")")
    notes = [note] if note else []
    if not outcomes:
        text = "\n".join(homeostat_lines + notes)
        if echo:
            print(text)
        return text, figure_paths
    table = outcome_table(outcomes)
    text = "\n".join(homeostat_lines + [format_table(table, outcomes)] + notes
                     + ([rings] if (rings := _ring_text(opened, figure_paths if figures else None,
                                                       out_dir)) else [])
                     + ([rule] if (rule := _assembly_text(opened)) else [])
                     + ([bonds] if (bonds := _breathing_text(opened)) else [])
                     + ([many] if (many := _many_gel_text(opened)) else [])
                     + ([map_text] if map_text else []))
    if figures:
        folder = Path(out_dir) if out_dir is not None else opened[0][0].parent
        target = folder / "analysis_outcomes.png"
        plot_outcomes(table, target)
        figure_paths.append(target)
        target = folder / "analysis_frequency.png"
        plot_frequency_histogram(outcomes, target)
        figure_paths.append(target)
    if echo:
        print(text)
    return text, figure_paths
