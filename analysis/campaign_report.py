"""The campaign's tables on the assembly rule for breathing gels, as text: what
``chemotaxis table campaign`` prints (:mod:`experiments.tables` is its command line).

For each ensemble folder (its manifest and one netCDF per replica, compacted or not):

* a note naming the seeds that a failed check stopped (the manifest's), which the tables
  leave out (:func:`analysis.campaign.failures_note`);
* one row per seed: the rule's class (:mod:`analysis.assembly`) at the end and
  ``lag`` (1000 T0) before it, settled or not, the figures behind the class, and beside
  them the old rules: the ring state of the last 2000 T0 (:func:`analysis.ring_timeline.ring_state`:
  P touching in >= 10 % of the records and turning at ``|omega| > 1e-4`` rad/T0, S touching
  and still, r turning apart, . neither), the screen's closed assembly (every pair below
  0.5 L0 in half the records of the last 1000 T0, :func:`analysis.screen_table.closed_assembly`)
  and the end-of-run classifier (:func:`analysis.outcomes.classify`); and the clusters of
  two or more gels bonded by the rule's cycle test over the last window
  (:func:`analysis.assembly.cycle_clusters`; for the row and the colony, where the ring's
  classes do not apply);
* the outcome table: pinwheel / still / other with Wilson intervals, the chirality split
  with its binomial test, each pinwheel's chirality and wave, and the pinwheel / still
  frequency ratio with a bootstrap interval (:mod:`analysis.campaign`);
* the classes against time (windows ending at 1000, 1500, ... T0), and with a folder of
  figures the figure ``<figures>/<folder>_classes.png``.

A folder of rows or colonies (replicas of any number of gels but four) gets the N-gel rule
instead (:mod:`analysis.many_gels`, :func:`many_gel_report`): per seed the clusters at the
end and ``lag`` before, settled when the partition is the same, the largest cluster's
distance from the box centre and its body turn, the rings of four and the pinwheels; the
clusters against time (consecutive windows of 1000 T0) with the largest cluster and the
number of clusters averaged over seeds (min-max); every ring's verdict; the pinwheels per
replica as a histogram; the settled count against ``need``; the times to the first pair, to
clusters of two or three and to one cluster (:mod:`analysis.cluster_milestones`); where
clusters part, at which bonds (:mod:`analysis.cluster_partings`), and whether a line parts
where its waves meet (:mod:`analysis.parting_waves`); the pinwheels' senses and whether
neighbours turn like gears (:mod:`analysis.pinwheel_gears`);
whether waves run along each cluster in a line, from the gels' firing order
(:mod:`analysis.chain_waves`); with a folder of figures, every seed's clusters against time
as ``<figures>/<folder>_clusters.png``.

:func:`pair_report` sets two ensembles side by side: of different scenes (a wall scene
against the open box: counts with Wilson intervals, Fisher's exact test per class, the
chirality split of each), or of the same seeds (the classes seed by seed, the means of R,
touching fraction and frequency with their spread, and the decision rule).

An ensemble can be read through extensions (:mod:`analysis.extensions`): folders that ran
some of its seeds further, whose replicas replace those seeds' shorter ones after a check
that they are the same runs carried further; :func:`check_extensions` refuses an extension
that matches no folder given.  Reads datasets only.
"""

from __future__ import annotations

from pathlib import Path

from analysis.assembly import AssemblyRule, cycle_clusters
from analysis.campaign import (SETTLE_LAG, SETTLED_NEEDED, TIMELINE_FIRST, TIMELINE_STEP,
                               class_timeline, compare_ensembles, comparison_text, contrast_text,
                               extension_text, failures_note, plot_class_timeline, seed_results,
                               seed_table, summary_text, timeline_text)
from analysis.extensions import load_extended, same_scene
from gel_errors import ParameterError

OLD_RING_WINDOW = 2000.0    # the ring timeline's window (analysis.ring_timeline.WINDOW)
OLD_CLOSED_WINDOW = 1000.0  # the screen table's window as run for results/four-gel-n8


def old_rules(ds) -> dict:
    """The old rules' verdicts on one replica (module docstring), as table cells."""
    from analysis.outcomes import classify
    from analysis.ring_timeline import last_window, ring_state
    out = {"old: ring state": ring_state(last_window(ds, OLD_RING_WINDOW))}
    if "surface_gap" in ds.variables:
        from analysis.screen_table import closed_assembly
        out["old: closed"] = closed_assembly(ds, OLD_CLOSED_WINDOW)
    out["old: classifier"] = classify(ds).outcome
    return out


def rule_clusters(ds) -> str:
    """Clusters of two or more gels bonded by the rule's cycle test
    (:func:`analysis.assembly.cycle_clusters`), as ``4`` or ``2+2``; ``-`` for none."""
    if "surface_gap" not in ds.variables:
        return "-"
    sizes = [s for s in cycle_clusters(ds) if s >= 2]
    return "+".join(str(s) for s in sizes) or "-"


def folder_report(folder, rule: AssemblyRule, lag: float = SETTLE_LAG, timeline: bool = True,
                  figures=None, first: float = TIMELINE_FIRST, step: float = TIMELINE_STEP,
                  old: bool = True, need: int = SETTLED_NEEDED, extensions=(),
                  fills=()) -> str:
    """The report of one ensemble folder (module docstring), its replicas extended by the
    folders ``extensions`` (:func:`analysis.extensions.load_extended`), and the seeds it
    lacks read from the folders ``fills`` (:func:`analysis.stand_ins.fill_replicas`)."""
    replicas, notes = load_extended(folder, extensions)
    own = {seed for seed, _ in replicas}
    filled = []
    if fills:
        from analysis.stand_ins import fill_replicas
        replicas, filled = fill_replicas(replicas, folder, fills)
    failed = failures_note(folder, replaced={seed for seed, _ in replicas} - own)
    notes = notes + ([failed] if failed else []) + filled
    if any(ds.sizes.get("gel") != 4 for _, ds in replicas):
        return many_gel_report(folder, replicas, notes, rule, lag, need, figures)
    results = seed_results(replicas, rule, lag)
    cells = {seed: old_rules(ds) for seed, ds in replicas} if old else {}
    for seed, ds in replicas:
        cells.setdefault(seed, {})["rule: clusters"] = rule_clusters(ds)
    name = Path(folder).name
    t_end = max(float(ds["time"].values[-1]) for _, ds in replicas)
    parts = [f"## {name}: {len(replicas)} replica(s), up to {t_end:.0f} T0", ""]
    parts += [f"- {note}" for note in notes] + ([""] if notes else [])
    parts += [seed_table(results, cells), "", summary_text(results), "",
              "extension (item 3): " + extension_text(results, need)]
    if timeline:
        ends, rows = class_timeline(replicas, rule, first, step)
        parts += ["", timeline_text(ends, rows)]
        if figures:
            target = Path(figures) / f"{name}_classes.png"
            target.parent.mkdir(parents=True, exist_ok=True)
            plot_class_timeline(ends, rows, target, title=name)
            parts += ["", f"figure: {target}"]
    return "\n".join(parts)


def many_gel_report(folder, replicas, notes, rule: AssemblyRule, lag: float = SETTLE_LAG,
                    need: int = SETTLED_NEEDED, figures=None) -> str:
    """The report of a folder of rows or colonies (any number of gels but four): the N-gel
    rule of :mod:`analysis.many_gels` per seed, the clusters against time with their spread
    over seeds, the rings of four at the end, the pinwheels per replica and the settled
    count (the same cluster partition at the end and ``lag`` before), the times to the first
    pair, to clusters of two or three and to one cluster
    (:mod:`analysis.cluster_milestones`), where clusters part and at which bonds
    (:mod:`analysis.cluster_partings`) and whether a line parts where its waves meet
    (:mod:`analysis.parting_waves`), when any replica ends with a ring of four the
    pinwheels' senses and whether neighbouring pinwheels turn like gears
    (:mod:`analysis.pinwheel_gears`), and the waves along every cluster in a line
    (:func:`analysis.chain_waves.chain_waves_text`); with a folder of ``figures``, the
    figure of every seed's clusters against time, ``<figures>/<folder>_clusters.png``
    (:func:`analysis.many_gel_figures.plot_cluster_timeline`)."""
    from analysis.chain_waves import chain_waves_text
    from analysis.cluster_milestones import milestones, milestones_markdown
    from analysis.cluster_partings import partings, partings_text
    from analysis.many_gels import campaign_text, classify_clusters
    from analysis.parting_waves import parting_waves, parting_waves_text
    results = [classify_clusters(ds, rule, lag=lag, label=f"seed {seed}") for seed, ds in replicas]
    sizes = sorted({int(ds.sizes["gel"]) for _, ds in replicas})
    t_end = max(float(ds["time"].values[-1]) for _, ds in replicas)
    parts = [f"## {Path(folder).name}: {len(replicas)} replica(s) of "
             f"{'/'.join(map(str, sizes))} gels, up to {t_end:.0f} T0", ""]
    parts += [f"- {note}" for note in notes] + ([""] if notes else [])
    parts.append(campaign_text(results, need, rule))
    parts += ["", "stages of gathering (analysis.cluster_milestones; the end of the first window "
              "in which each holds, T0; first touch: the first record within "
              f"{rule.contact_gap:g} L0):", "",
              milestones_markdown(milestones(ds, r, rule.contact_gap)
                                  for (_, ds), r in zip(replicas, results))]
    parted = [partings(r, ds) for (_, ds), r in zip(replicas, results)]
    one_size = sizes[0] if len(sizes) == 1 else None
    parts += ["", partings_text([p for found in parted for p in found], n_gels=one_size)]
    meet = parting_waves_text([w for (_, ds), r, found in zip(replicas, results, parted)
                               for w in parting_waves(ds, r, found)], n_gels=one_size)
    if meet:
        parts += ["", meet]
    if any(r.rings for r in results):
        from analysis.pinwheel_gears import gears_text
        parts += ["", gears_text(results)]
    waves = chain_waves_text(replicas, results)
    if waves:
        parts += ["", waves]
    if figures:
        from analysis.many_gel_figures import plot_cluster_timeline
        target = Path(figures) / f"{Path(folder).name}_clusters.png"
        plot_cluster_timeline(results, target, title=f"{Path(folder).name}: clusters against time")
        parts += ["", f"figure: {target}"]
    return "\n".join(parts)


def check_extensions(folders, extensions) -> None:
    """Refuse an extension folder that ran the scene and overrides of none of ``folders``."""
    for ext in extensions:
        if not any(same_scene(folder, ext) for folder in folders):
            raise ParameterError("extended_by", ext,
                                 "a folder that ran the scene and overrides of one of "
                                 f"{[str(f) for f in folders]}")


def pair_report(a, b, rule: AssemblyRule, lag: float = SETTLE_LAG, same_seeds: bool = True,
                extensions=()) -> str:
    """Two ensembles side by side: seed by seed when they ran the same seeds
    (``same_seeds``; A the larger dt), else as two samples of different scenes."""
    ra, rb = (seed_results(load_extended(f, extensions)[0], rule, lag) for f in (a, b))
    names = (Path(a).name, Path(b).name)
    if same_seeds:
        return comparison_text(compare_ensembles(ra, rb), names)
    return contrast_text(ra, rb, names)
