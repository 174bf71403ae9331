"""Each replica's ring state in sliding windows: has the outcome stopped changing?

:func:`analysis.ring.outcomes_over_time` counts the outcomes of runs cut at a few times,
each on the late half of the cut, so a late change is blurred over thousands of T0.  Here
every replica is looked at in windows of fixed length (``window``, default 2000 T0, about
50 periods) whose ends step by ``step`` (default 1000 T0).  In each window the ring
(:func:`analysis.ring.ring_summary` over the whole window) is in one of four states:

* ``P``: every neighbour pair touches (:data:`analysis.clusters.TOUCHING`) and the ring
  turns: the review's pinwheel of breathing gels;
* ``S``: touching and still: its non-rotating assembly;
* ``r``: turning without touching;
* ``.``: neither.

A replica whose last windows share one state has settled; the table gives, per replica,
the time since which it has held its final state, and the figure is the same raster.
:func:`final_statistics` is the outcome table of the last window: each state's count with
its Wilson interval, the chirality of the pinwheels, how many turn against their wave, and
the frequency of pinwheels against still assemblies with a bootstrap interval.
Reads datasets only.
"""

from __future__ import annotations

import numpy as np

from analysis.dataset import times
from analysis.ring import frequency_ratio_text, ring_summary

#: window length and step of the timeline (T0)
WINDOW = 2000.0
STEP = 1000.0
#: state symbols, in the order of the figure's colour scale
STATES = (".", "r", "S", "P")
STATE_NAMES = {".": "apart, still", "r": "apart, turning", "S": "touching, still",
               "P": "touching, turning"}


def window_ends(t_end: float, window: float = WINDOW, step: float = STEP) -> np.ndarray:
    """Ends of the windows that fit in a run of length ``t_end``."""
    return np.arange(window, t_end + 1e-9, step)


def state_of(summary) -> str:
    """The state symbol of a :class:`analysis.ring.RingSummary`."""
    turning = summary.chirality != "none"
    if summary.touching:
        return "P" if turning else "S"
    return "r" if turning else "."


def ring_state(ds) -> str:
    """The state of a ring over the whole of ``ds`` (one window)."""
    return state_of(ring_summary(ds, late_fraction=1.0))


def last_window(ds, window: float = WINDOW):
    """The last ``window`` T0 of a replica."""
    t = times(ds)
    return ds.sel(time=slice(t[-1] - window, None))


def timeline(ds, window: float = WINDOW, step: float = STEP) -> tuple[np.ndarray, list[str]]:
    """(window ends, the ring state in each window) of one replica."""
    t = times(ds)
    ends = window_ends(float(t[-1] - t[0]), window, step) + t[0]
    return ends, [ring_state(ds.sel(time=slice(e - window, e))) for e in ends]


def settled_since(ends: np.ndarray, states: list[str], window: float = WINDOW) -> float:
    """Start of the first window of the final run of equal states (T0)."""
    k = len(states) - 1
    while k > 0 and states[k - 1] == states[-1]:
        k -= 1
    return float(ends[k] - window)


def timelines(datasets, window: float = WINDOW, step: float = STEP) -> list:
    """:func:`timeline` of every replica, to hand to the table and the figure alike."""
    return [timeline(ds, window, step) for ds in datasets]


def timeline_table(datasets, labels, window: float = WINDOW, step: float = STEP,
                   computed=None) -> str:
    """Text: one row of states per replica, its final state and since when it has held it,
    then the count of each state per window.  ``computed``: :func:`timelines` of the
    datasets, if already at hand."""
    computed = computed if computed is not None else timelines(datasets, window, step)
    rows = [(label, *line) for line, label in zip(computed, labels)]
    ends = max((r[1] for r in rows), key=len)
    lines = [f"ring timeline (windows of {window:g} T0 every {step:g} T0; P touching and "
             f"turning, S touching and still, r turning apart, . neither)",
             f"ring {'replica':<36} " + " ".join(f"{e:>5.0f}" for e in ends)
             + "  final since"]
    for label, e, states in rows:
        lines.append(f"ring {label:<36} " + " ".join(f"{s:>5}" for s in states)
                     + f"  {states[-1]:>5} {settled_since(e, states, window):5.0f}")
    for state in ("P", "S", "r"):
        counts = [sum(len(r[2]) > i and r[2][i] == state for r in rows) for i in range(len(ends))]
        lines.append(f"ring {'count ' + state:<36} " + " ".join(f"{c:>5d}" for c in counts))
    return "\n".join(lines)


def plot_timeline(datasets, labels, path, window: float = WINDOW, step: float = STEP,
                  computed=None):
    """Raster of the states: replicas down, window ends across (``computed`` as for
    :func:`timeline_table`)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    rows = computed if computed is not None else timelines(datasets, window, step)
    ends = max((r[0] for r in rows), key=len)
    grid = np.full((len(rows), len(ends)), np.nan)
    for i, (_, states) in enumerate(rows):
        grid[i, :len(states)] = [STATES.index(s) for s in states]
    colours = ["#dddddd", "#9ecae1", "#fdae6b", "#d62728"]
    fig, ax = plt.subplots(figsize=(8, 0.22 * len(rows) + 1.6))
    step_half = 0.5 * (ends[1] - ends[0]) if len(ends) > 1 else 0.5 * window
    ax.imshow(grid, aspect="auto", cmap=ListedColormap(colours), vmin=-0.5, vmax=3.5,
              interpolation="nearest",
              extent=(ends[0] - step_half, ends[-1] + step_half, len(rows) - 0.5, -0.5))
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels(labels, fontsize=6)
    ax.set_xlabel(f"end of the {window:g} T0 window (T0)")
    ax.legend(handles=[Patch(color=c, label=STATE_NAMES[s]) for c, s in zip(colours, STATES)],
              fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    from analysis.plots import save_figure
    path = save_figure(fig, path)
    plt.close(fig)
    return path


def final_statistics(datasets, window: float = WINDOW) -> str:
    """The outcome table of the last window of every replica (module docstring)."""
    from analysis.statistics import wilson_interval
    summaries = [ring_summary(last_window(ds, window), late_fraction=1.0) for ds in datasets]
    states = [state_of(s) for s in summaries]
    n = len(states)
    lines = [f"ring last {window:g} T0 of {n} replica(s), Wilson 95 % intervals"]
    for state in ("P", "S", "r", "."):
        k = states.count(state)
        lo, hi = wilson_interval(k, n)
        lines.append(f"ring {state} {STATE_NAMES[state]:<18} {k:3d}  {k / n:.3f}  [{lo:.3f}, {hi:.3f}]")
    pinwheels = [s for s, st in zip(summaries, states) if st == "P"]
    still = [s for s, st in zip(summaries, states) if st == "S"]
    ccw = sum(s.chirality == "ccw" for s in pinwheels)
    lines.append(f"ring chirality of the P rings: ccw {ccw}, cw {len(pinwheels) - ccw}")
    opposite = [s.wave_opposite_rotation for s in pinwheels if s.wave_opposite_rotation is not None]
    lines.append(f"ring P rings whose wave runs against the rotation: {sum(opposite)} of {len(opposite)}")
    for name, a, b in (("P / S", pinwheels, still),
                       ("P / all others", pinwheels, [s for s, st in zip(summaries, states)
                                                      if st != "P"])):
        if a and b:
            lines.append(frequency_ratio_text(f"ring frequency {name}", a, b))
    return "\n".join(lines)
