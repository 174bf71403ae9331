"""The firing table as text (what ``chemotaxis table firing`` prints;
:mod:`experiments.tables` is its command line): lags around the ring, the splay test and
the split of the period, per seed and per class of the assembly rule.

For each ensemble folder (read through extension folders as the campaign's table reads
them, :mod:`analysis.extensions`): each seed's class at its end
(:func:`analysis.assembly.classify_assembly`) and its firing pattern over the last
``window`` T0 (:func:`analysis.firing.firing_pattern`, whose docstring defines every
column); then, per class, the mean, the standard deviation across seeds and the range of
each figure.  Reading every ``every``-th record only, from the ``offset``-th, gives the
same runs at a coarser sampling, to see what the records' spacing does to the figures.

With ``onsets``, the earliest onset after a firing (the record's estimate of the
refractory time) and the shortest cycle of any gel over the whole runs
(:func:`analysis.firing.onset_delays`); with ``activator``, for the replicas that keep
``mean_u``, the check of the refractory's definition
(:func:`analysis.firing.activator_check`).  Reads datasets only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.assembly import CLASSES, classify_assembly
from analysis.extensions import load_extended
from analysis.firing import WINDOW, activator_check, firing_pattern, onset_delays, summarise
from gel_errors import ParameterError

#: the columns of the class table: (figure, header)
SUMMARY_COLUMNS = (("period", "P"), ("forward_lag", "lag"), ("lag_ratio", "4 lag / P"),
                   ("splay_deviation", "max pair |4 lag / P - 1|"), ("refractory", "R"),
                   ("build_up", "B"), ("excited", "E"), ("latency", "L"),
                   ("onset_offset", "O"))


def _f(value, spec=".2f") -> str:
    return "-" if not np.isfinite(value) else format(value, spec)


def folder_patterns(folder, extensions=(), window=WINDOW, every=1, offset=0):
    """``[(seed, class, FiringPattern)]`` of a folder's replicas (read through
    ``extensions``), each read at every ``every``-th record from the ``offset``-th."""
    replicas, notes = load_extended(folder, extensions)
    out = []
    for seed, ds in replicas:
        cls = classify_assembly(ds).cls
        if every > 1 or offset:
            ds = ds.isel(time=slice(offset, None, every))
        out.append((seed, cls, firing_pattern(ds, window)))
    return out, notes


def seed_table(rows) -> str:
    head = ("| seed | class | P | lags around the ring (ccw) | wave | 4 lag / P | max pair "
            "deviation | splay | R | B | E | L | O | cycles | records every |")
    lines = [head, "|" + "---|" * 15]
    for seed, cls, p in rows:
        lags = " ".join(f"{x:+.2f}" for x in p.lags) or "-"
        lines.append(
            f"| {seed} | {cls} | {_f(p.period)} | {lags} | {p.wave} | {_f(p.lag_ratio, '.3f')} | "
            f"{_f(p.splay_deviation, '.3f')} | {'yes' if p.splay else 'no'} | "
            f"{_f(p.refractory[0])} +- {_f(p.refractory[1])} | {_f(p.build_up[0])} +- "
            f"{_f(p.build_up[1])} | {_f(p.excited[0])} | "
            f"{_f(p.latency[0])} +- {_f(p.latency[1])} | "
            f"{_f(p.onset_offset[0])} +- {_f(p.onset_offset[1])} | {p.n_cycles} | "
            f"{_f(p.spacing, 'g')} |")
    return "\n".join(lines)


def class_table(rows) -> str:
    """Per class: rings, splay rings, and each figure's mean +- sd across seeds [min, max]."""
    head = "| class | rings | splay | " + " | ".join(h for _, h in SUMMARY_COLUMNS) + " |"
    lines = [head, "|" + "---|" * (3 + len(SUMMARY_COLUMNS))]
    for cls in CLASSES:
        patterns = [p for _, c, p in rows if c == cls]
        if not patterns:
            continue
        s = summarise(patterns)
        spec = {"lag_ratio": ".3f", "splay_deviation": ".3f"}
        cells = []
        for name, _ in SUMMARY_COLUMNS:
            mean, sd, lo, hi, n = s[name]
            k = spec.get(name, ".2f")
            cells.append("-" if n == 0 else
                         f"{_f(mean, k)} +- {_f(sd, k)} [{_f(lo, k)}, {_f(hi, k)}]")
        lines.append(f"| {cls} | {len(patterns)} | {s['splay'][0]} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def within_ring_line(rows) -> str:
    """The mean over rings of the spread over cycles (sd) of the lag, R, B and L, per class."""
    parts = []
    for cls in ("pinwheel", "still"):
        patterns = [p for _, c, p in rows if c == cls]
        if not patterns:
            continue
        lag = np.nanmean([np.mean(p.lag_sds) for p in patterns])
        r, b, lat = (np.nanmean([getattr(p, n)[1] for p in patterns])
                     for n in ("refractory", "build_up", "latency"))
        parts.append(f"{cls}: lag {lag:.2f}, R {r:.2f}, B {b:.2f}, L {lat:.2f}")
    return "spread over the cycles of a ring (sd, T0; mean over rings): " + "; ".join(parts)


def activator_text(folder, extensions=(), window=WINDOW, every=1, offset=0) -> str:
    """One line per replica that keeps ``mean_u`` (:func:`analysis.firing.activator_check`)."""
    replicas, _ = load_extended(folder, extensions)
    lines = []
    for seed, ds in replicas:
        if "mean_u" not in ds.variables:
            continue
        cls = classify_assembly(ds).cls
        c = activator_check(ds.isel(time=slice(offset, None, every)), window)
        lines.append(f"- seed {seed} ({cls}): at the trough of mean_v, mean_u / mean_v = "
                     f"{_f(c.u_over_v[0], '.3f')} +- {_f(c.u_over_v[1], '.3f')}; mean_u lowest "
                     f"{_f(c.u_lead[0])} +- {_f(c.u_lead[1])} T0 before it ({c.n_cycles} cycles)")
    return "\n".join(lines) or "- no replica keeps mean_u"


def onsets_text(folder, extensions=(), window=WINDOW, every=1, offset=0) -> str:
    """The earliest onset and the shortest cycle of any gel over the whole runs of a folder
    (:func:`analysis.firing.onset_delays`), with where they happened, and low quantiles."""
    replicas, _ = load_extended(folder, extensions)
    rows = []
    for seed, ds in replicas:
        d = onset_delays(ds.isel(time=slice(offset, None, every)), window)
        rows.append(np.column_stack([d, np.full(len(d), seed)]))
    d = np.concatenate(rows) if rows else np.empty((0, 5))
    if not len(d):
        return "- no cycles"
    k, j = int(np.argmin(d[:, 0])), int(np.argmin(d[:, 1]))
    q = ", ".join(f"{100 * x:g} % {np.quantile(d[:, 0], x):.2f}" for x in (0.001, 0.01, 0.5))
    return (f"- over {len(d)} gel cycles of the whole runs (windows of {window:g} T0): earliest "
            f"onset R = {d[k, 0]:.2f} T0 after a firing (seed {d[k, 4]:.0f}, gel {d[k, 3]:.0f}, "
            f"t = {d[k, 2]:.0f}); quantiles of R: {q}; shortest cycle {d[j, 1]:.2f} T0 (seed "
            f"{d[j, 4]:.0f}, gel {d[j, 3]:.0f}, t = {d[j, 2]:.0f})")


def check_sampling(every, offset) -> None:
    """Refuse a sampling that is not every ``every`` >= 1 records from ``0 <= offset <
    every``."""
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ParameterError("every", every, "an integer >= 1")
    if isinstance(offset, bool) or not isinstance(offset, int) or not 0 <= offset < every:
        raise ParameterError("offset", offset, f"an integer 0 <= offset < every = {every}")


def firing_report(folder, extensions=(), window=WINDOW, every=1, offset=0, seeds=True,
                  onsets=False, activator=False) -> str:
    """The firing table of one folder: the seed table (``seeds``), the class table, the
    spread within a ring, and the onsets and the activator check when asked."""
    check_sampling(every, offset)
    rows, notes = folder_patterns(folder, extensions, window, every, offset)
    spacing = np.nanmedian([p.spacing for _, _, p in rows])
    parts = [f"## {Path(folder).name}: {len(rows)} replica(s), firing over the last "
             f"{window:g} T0, records every {spacing:g} T0\n"]
    parts += [f"- {note}" for note in notes] + ([""] if notes else [])
    if seeds:
        parts += [seed_table(rows), ""]
    parts += [class_table(rows), "", within_ring_line(rows), ""]
    if onsets:
        parts += [onsets_text(folder, extensions, window, every, offset), ""]
    if activator:
        parts += [activator_text(folder, extensions, window, every, offset), ""]
    return "\n".join(parts)
