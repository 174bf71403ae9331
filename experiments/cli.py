"""The chemotaxis command line.

Bad input and numerical stops print one line and exit with status 2; a run stopped by
SIGINT or SIGTERM writes what it recorded and exits with 130 or 143; an output that
could not be written (disk full, quota, I/O error) prints one line saying what was kept
and exits with 74; a traceback means a bug.  The simulation and analysis packages are imported only by the command that
needs them, so ``--help`` answers at once.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from experiments.parser import COUNT, Parser, bounded
from experiments.runs.stopping import RunInterrupted

DESCRIPTION = ("Simulate BZ gels in solution (gel lattice spring model): run scenes and "
               "ensembles, analyse the results.")


def _expected_error(err) -> bool:
    """Bad input or a numerical stop (exit 2).  Checked against the error classes of the
    modules already imported: an error of a class can only come from its loaded module."""
    kinds = []
    for module, names in (("gel_errors", ("ParameterError", "StabilityError")),):
        if module in sys.modules:
            kinds += [getattr(sys.modules[module], name) for name in names]
    return bool(kinds) and isinstance(err, tuple(kinds))


def _cmd_run(args) -> int:
    from experiments.runs.run import run_scene

    label = args.scene or "default"
    print(f"chemotaxis run: scene {label!r}, seed {args.seed}")
    ds, out = run_scene(args.scene, seed=args.seed, overrides=args.set or [], out=args.out,
                        t_end=args.t_end, quiet=args.quiet,
                        checkpoint_every=args.checkpoint_every, resume=args.resume,
                        force=args.force, check_space=not args.no_space_check)
    print(f"  {ds.attrs['title']}: {ds.sizes['gel']} gel(s), {ds.attrs['steps']} steps of "
          f"dt = {ds.attrs['dt']} to t = {float(ds.time[-1]):.6g} T0 in "
          f"{ds.attrs['wall_time_s']:.1f} s ({ds.attrs['stop_reason']})")
    print(f"  time-step limits: {ds.attrs['dt_limits']} (binding: {ds.attrs['binding_limit']})")
    v0, v1 = float(ds.volume[0].sum()), float(ds.volume[-1].sum())
    means = ", ".join(f"{name.replace('_', ' ')} {float(ds[name][-1].mean()):.4g}"
                      for name in ("mean_u", "mean_v", "mean_c", "temperature", "tip_height")
                      if name in ds)
    print(f"  gel volume {v0:.4g} -> {v1:.4g}; at the end: {means}")
    print(f"  output: {Path(out).resolve()}  (open with xarray.open_dataset)")
    print(f"  next: chemotaxis analyze {out}")
    return 0


def _cmd_scenes(args) -> int:
    from experiments.scenes import list_scenes
    for name, title in list_scenes().items():
        print(f"{name:24s} {title}")
    return 0


def _cmd_analyze(args) -> int:
    from analysis.report import analyze
    _, figures = analyze(args.paths, out_dir=args.figures, figures=not args.no_figures,
                         echo=True)
    if figures:
        folders = sorted({str(Path(f).parent.resolve()) for f in figures})
        print(f"  {len(figures)} figure(s) in {', '.join(folders)}")
    return 0


def _cmd_movie(args) -> int:
    from analysis.movie import write_movie
    out, n, frames = write_movie(args.run, args.out, args.fps, force=args.force,
                                 records_every=args.from_records)
    print(f"chemotaxis movie: {n} frames ({frames.source}, t = {frames.time[0]:g} to "
          f"{frames.time[-1]:g} T0) written to {out}")
    return 0


def _cmd_ensemble(args) -> int:
    """Run, resume or extend an ensemble; exit 0 when every seed is done, 1 when some failed."""
    from experiments.ensembles.runner import run_ensemble

    scene, seeds, out, overrides = _ensemble_target(args)
    workers = _workers(args.workers)
    where = f"scheduler {args.scheduler}" if args.scheduler else f"{workers or 2} local workers"
    print(f"chemotaxis ensemble: scene {scene!r}, {len(seeds)} seeds "
          f"({seeds[0]}..{seeds[-1]}), {where}")
    try:
        result = run_ensemble(scene, seeds, out, overrides=overrides,
                              t_end=args.t_end, workers=workers, scheduler=args.scheduler,
                              retry_failed=args.retry_failed, progress=not args.quiet,
                              checkpoint_every=args.checkpoint_every,
                              keep_final_state=not args.no_final_state,
                              max_resumes=_max_resumes(args.max_resumes),
                              branch_from=args.branch_from)
    except KeyboardInterrupt:  # Ctrl-C in the parent: the workers stop with it
        print(f"chemotaxis: interrupted: finished replicas are kept in {out}, running ones "
              "keep their last checkpoint; the same command resumes", file=sys.stderr)
        return 130
    print(f"  {result.tally()}")
    print(f"  ran {len(result.ran)} replica(s) in {result.wall_time_s:.1f} s "
          f"({len(result.extended)} extended from their final states), "
          f"skipped {len(result.skipped)} already done")
    for seed, n in sorted(result.resumed.items()):
        print(f"  seed {seed} lost its worker and was resumed {n} time(s)")
    for seed, entry in result.failed.items():
        print(f"  seed {seed} failed: {entry.get('error_type')}: {entry.get('error')}")
    if result.failed and not args.retry_failed:
        print("  (rerun with --retry-failed to retry the failed seeds)")
    print(f"  files: {Path(out).resolve()}  (manifest.json; open all finished replicas "
          f"with experiments.ensemble.open_ensemble)")
    return 1 if result.failed else 0


def _count(flag, text, least):
    """An integer option ``>= least`` (None when not given)."""
    from gel_errors import ParameterError

    if text is None:
        return None
    try:
        value = int(text)
    except ValueError:
        raise ParameterError(flag, text, f"an integer >= {least}") from None
    if value < least:
        raise ParameterError(flag, text, f"an integer >= {least}")
    return value


def _workers(text):
    """``--workers`` as an int >= 1 (None: not given)."""
    return _count("--workers", text, 1)


def _cmd_screen(args) -> int:
    """Run, resume or extend every point of a screen file, then write its regime table;
    exit 0 when every replica of every point is done, 1 when some failed."""
    from experiments.screen import run_screen

    print(f"chemotaxis screen: {args.file} into {args.out}")
    try:
        result = run_screen(args.file, args.out, t_end=args.t_end,
                            workers=_workers(args.workers), scheduler=args.scheduler,
                            checkpoint_every=args.checkpoint_every,
                            retry_failed=args.retry_failed,
                            max_resumes=_max_resumes(args.max_resumes),
                            progress=not args.quiet, figure=not args.no_figure, echo=print)
    except KeyboardInterrupt:
        print(f"chemotaxis: interrupted: finished replicas are kept in {args.out}, running "
              "ones keep their last checkpoint; the same command resumes", file=sys.stderr)
        return 130
    for name, ensemble in result.ensembles.items():
        resumed = sum(ensemble.resumed.values())
        print(f"  {name}: {ensemble.tally()}; ran {len(ensemble.ran)} "
              f"({len(ensemble.extended)} extended), skipped {len(ensemble.skipped)}"
              + (f", {resumed} resume(s) after lost workers" if resumed else ""))
    print()
    print(result.table)
    print()
    for name, seeds in result.failed.items():
        print(f"  {name}: seeds {', '.join(map(str, seeds))} failed (see "
              f"{Path(args.out) / name / 'manifest.json'}; --retry-failed reruns them)")
    shown = [str(p) for p in (result.table_path, result.figure_path) if p is not None]
    print(f"  table and figure: {', '.join(shown)}")
    return 1 if result.failed else 0


def _max_resumes(text):
    """``--max-resumes`` as an int >= 0 (None: the runner's default)."""
    return _default_max_resumes() if text is None else _count("--max-resumes", text, 0)


def _default_max_resumes() -> int:
    from experiments.ensembles.runner import MAX_RESUMES
    return MAX_RESUMES


def _ensemble_target(args):
    """``(scene, seeds, out folder, overrides)``: as given, or, when the scene argument is
    an ensemble folder, that folder's (``--seeds`` and ``--set`` may still narrow or
    repeat them; they are compared with the folder's as on any resume)."""
    from experiments.ensembles.folder import MANIFEST_NAME, parse_seeds, read_manifest

    from gel_errors import ParameterError

    folder = Path(args.scene)
    if folder.is_dir():
        manifest = read_manifest(folder)
        if manifest is None:
            raise ParameterError("scene", args.scene, f"a scene name, a .toml file or an "
                                 f"ensemble folder (this folder has no {MANIFEST_NAME})")
        if args.out is not None and Path(args.out).resolve() != folder.resolve():
            raise ParameterError("--out", args.out, f"omitted or {args.scene} when the "
                                 "scene argument is an ensemble folder")
        # every seed asked of this folder, started or not (a runner stopped before all
        # seeds began has entries for the started ones only)
        known = {int(s) for s in manifest["seeds"]} | set(manifest.get("requested_seeds", []))
        seeds = parse_seeds(args.seeds if args.seeds is not None else sorted(known))
        overrides = args.set if args.set is not None else manifest.get("overrides", [])
        return manifest.get("scene_argument", manifest["scene"]), seeds, folder, overrides
    for flag, value in (("--seeds", args.seeds), ("--out", args.out)):
        if value is None:
            raise ParameterError(flag, None, "a value: it is required with a scene (an "
                                 "ensemble folder as the first argument brings its own)")
    return args.scene, parse_seeds(args.seeds), args.out, args.set or []


STUDY_COMMANDS = {"accuracy": "studies.numerics.accuracy", "bench": "studies.bench.suite",
                  "stability": "studies.numerics.stability"}
"""The commands that run a study, and the study module each runs.  The studies sit on top
of the project and may use all of it, so the command line reaches them by module name
when asked to run one, never by an import (``tests/test_layers.py`` holds the rule)."""


def _study_main(command: str):
    """The ``main`` of the study that ``command`` runs."""
    import importlib

    return importlib.import_module(STUDY_COMMANDS[command]).main


def _cmd_table(args) -> int:
    """The tables of the Results page (:mod:`experiments.tables`, imported only here)."""
    from experiments.tables import run

    return run(args.rest)


def _cmd_compact(args) -> int:
    from experiments.compact import compact_folder, parse_pairs

    digits = parse_pairs("digits", args.digits, int, "NAME=N with N an integer from 0 to 7")
    clip = parse_pairs("clip", args.clip, float, "NAME=MAX with MAX a finite number")
    files = compact_folder(args.src, args.dst, args.every, args.keep, digits, clip, args.since)
    size = sum(f.stat().st_size for f in files)
    print(f"{len(files)} replicas -> {args.dst} ({size / 1e6:.1f} MB)")
    return 0


def _cmd_accuracy(args) -> int:
    _study_main("accuracy")([args.scene, "--t-end", str(args.t_end), "--repeats",
                             str(args.repeats), "--out", args.out])
    return 0


def _cmd_stability(args) -> int:
    _study_main("stability")()
    return 0


def _cmd_bench(args) -> int:
    _study_main("bench")(["--json", args.json] + (["--quick"] if args.quick else []))
    return 0


def _version() -> str:
    from importlib import metadata
    try:
        return metadata.version("chemotaxis-gels")
    except metadata.PackageNotFoundError:  # a source tree that is not installed
        return "0+unknown"


SEED_HELP = "root seed of the run's SeedSequence, an integer 0 <= N < 2**63 (default 0)"
T_END_HELP = "end time in T0, overriding the scene's run.t_end"


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="chemotaxis", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one scene (default: a small default scene)")
    run.add_argument("scene", nargs="?", default=None, help="shipped scene name or .toml path")
    run.add_argument("--seed", type=int, default=0, help=SEED_HELP)
    run.add_argument("--t-end", type=float, default=None, metavar="T", help=T_END_HELP)
    run.add_argument("--set", action="append", metavar="KEY=VALUE",
                     help="override a scene value, e.g. gel.params.chi0=0.35 (repeatable)")
    run.add_argument("--out", default=None, help="output netCDF file")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--checkpoint-every", type=float, default=None, metavar="T",
                     help="save the full state every T of simulated time (world scenes)")
    run.add_argument("--resume", action="store_true",
                     help="continue from <out>.checkpoint, else from a kept final state "
                          "<out>.final.checkpoint, when one exists (same scene, overrides "
                          "and seed; a larger --t-end extends the run)")
    run.add_argument("--force", action="store_true",
                     help="overwrite an existing output file (refused otherwise)")
    run.add_argument("--no-space-check", action="store_true",
                     help="start even when the estimated output exceeds the free space")
    run.set_defaults(func=_cmd_run)
    scenes = sub.add_parser("scenes", help="list the shipped scenes")
    scenes.set_defaults(func=_cmd_scenes)
    analyze = sub.add_parser("analyze", help="classify runs, print the outcome table, draw figures")
    analyze.add_argument("paths", nargs="+", help="netCDF files or folders of them")
    analyze.add_argument("--figures", default=None, help="folder for figures (default: next to the files)")
    analyze.add_argument("--no-figures", action="store_true")
    analyze.set_defaults(func=_cmd_analyze)
    movie = sub.add_parser("movie", help="top view of the gels over the floor's u: mp4 with "
                           "ffmpeg (on the PATH or from imageio-ffmpeg), else GIF (uses the "
                           "run's frames, else its snapshots)")
    movie.add_argument("run", help="netCDF file of a world run")
    movie.add_argument("--out", default=None, help="mp4 or gif file (default: beside the run)")
    movie.add_argument("--fps", type=int, default=10, help="frames per second (default 10)")
    movie.add_argument("--force", action="store_true", help="replace an existing movie file")
    movie.add_argument("--from-records", type=float, default=None, metavar="T",
                       help="draw the frames from the run's records, one every T T0: each gel "
                            "a square of its volume filled by its mean v (for runs without "
                            "frames)")
    movie.set_defaults(func=_cmd_movie)
    ens = sub.add_parser("ensemble", help="run seeded replicas of a scene on dask (resumable, "
                         "extensible)")
    ens.add_argument("scene", help="shipped scene name or .toml path, or an ensemble folder "
                     "(its scene, seeds and overrides; with a later --t-end, extends it)")
    ens.add_argument("--seeds", default=None,
                     help="seeds: start:stop (stop excluded) or a,b,c (required with a scene)")
    ens.add_argument("--out", default=None,
                     help="folder for the replica files and manifest.json (required with a "
                          "scene)")
    ens.add_argument("--workers", default=None, metavar="N",
                     help="worker processes of the local cluster (default 2)")
    ens.add_argument("--scheduler", default=None, metavar="ADDR",
                     help="submit to an existing dask scheduler, e.g. tcp://host:8786")
    ens.add_argument("--t-end", type=float, default=None, metavar="T", help=T_END_HELP)
    ens.add_argument("--set", action="append", metavar="KEY=VALUE",
                     help="override a scene value for every replica (repeatable)")
    ens.add_argument("--retry-failed", action="store_true", help="rerun seeds marked failed")
    ens.add_argument("--checkpoint-every", type=float, default=None, metavar="T",
                     help="checkpoint each replica every T of simulated time (world scenes)")
    ens.add_argument("--no-final-state", action="store_true",
                     help="do not keep each replica's final state (<replica>.nc.final."
                          "checkpoint); without it the ensemble cannot be extended")
    ens.add_argument("--max-resumes", default=None, metavar="N",
                     help="resume a replica whose worker is lost (killed, crashed) from its "
                          "last checkpoint up to N times before marking it failed (default 3)")
    ens.add_argument("--branch-from", default=None, metavar="DIR",
                     help="start each new replica from the same seed's final state in the "
                          "ensemble folder DIR (or, for a seed that failed there, its last "
                          "checkpoint), when it repeats that run bit for bit up to there (the "
                          "same scene and seed but a [light] whose t_on is no earlier), or "
                          "switches the corner guard on from there")
    ens.add_argument("--quiet", action="store_true", help="no progress line")
    ens.set_defaults(func=_cmd_ensemble)
    scr = sub.add_parser("screen", help="run every point of a screen file as a resumable "
                         "ensemble, then write the regime table and figure")
    scr.add_argument("file", help="screen file (.toml): a scene, its seeds and its points "
                     "(docs/guide/ensembles.md, \"Screens\")")
    scr.add_argument("--out", required=True,
                     help="folder of the screen: one ensemble folder per point, screen.json, "
                          "regime_table.md, regime_R.png")
    scr.add_argument("--t-end", type=float, default=None, metavar="T",
                     help="end time in T0 of every replica, overriding the file's; a later "
                          "one extends a finished screen")
    scr.add_argument("--workers", default=None, metavar="N",
                     help="worker processes of the local cluster (default: the file's, else 2)")
    scr.add_argument("--scheduler", default=None, metavar="ADDR",
                     help="submit to an existing dask scheduler, e.g. tcp://host:8786")
    scr.add_argument("--checkpoint-every", type=float, default=None, metavar="T",
                     help="checkpoint each replica every T of simulated time (default: the "
                          "file's)")
    scr.add_argument("--retry-failed", action="store_true", help="rerun seeds marked failed")
    scr.add_argument("--max-resumes", default=None, metavar="N",
                     help="resume a replica whose worker is lost up to N times (default 3)")
    scr.add_argument("--no-figure", action="store_true", help="write the table only")
    scr.add_argument("--quiet", action="store_true", help="no progress line")
    scr.set_defaults(func=_cmd_screen)
    table = sub.add_parser("table", add_help=False,
                           help="the tables of the Results page from ensemble folders: "
                           "campaign, light, firing, screen (chemotaxis table --help)")
    table.add_argument("rest", nargs=argparse.REMAINDER)
    table.set_defaults(func=_cmd_table)
    compact = sub.add_parser("compact", help="compact copies of an ensemble folder's finished "
                             "replicas (every N-th record, float32, chosen variables)")
    compact.add_argument("src", help="ensemble folder with manifest.json")
    compact.add_argument("dst", help="folder for the compact copies and the manifest")
    compact.add_argument("--every", type=COUNT, default=2, metavar="N",
                         help="keep every N-th record, an integer >= 1 (default 2)")
    compact.add_argument("--keep", nargs="+", default=None, metavar="NAME",
                         help="keep only these data variables (default: all)")
    compact.add_argument("--digits", nargs="+", default=[], metavar="NAME=N",
                         help="store NAME rounded to N decimal digits (N from 0 to 7)")
    compact.add_argument("--clip", nargs="+", default=[], metavar="NAME=MAX",
                         help="store values of NAME above MAX as MAX")
    compact.add_argument("--since", type=bounded(float, lambda t: True, "a finite time (T0)"),
                         default=None, metavar="T",
                         help="keep only the records from time T on (a finite time)")
    compact.set_defaults(func=_cmd_compact)
    accuracy = sub.add_parser("accuracy", help="error against run time for each integrator")
    accuracy.add_argument("scene", nargs="?", default="bz-gel",
                          help="scene to measure (default bz-gel)")
    accuracy.add_argument("--t-end", type=float, default=300.0, metavar="T",
                          help="simulated time of each run in T0 (default 300)")
    accuracy.add_argument("--repeats", type=int, default=3, metavar="N",
                          help="timed repeats of each run; the fastest counts (default 3)")
    accuracy.add_argument("--out", default="accuracy", metavar="DIR",
                          help="folder for the netCDF table and the figure (default accuracy)")
    accuracy.set_defaults(func=_cmd_accuracy)
    stability = sub.add_parser("stability", help="run the stiff and extreme cases, print a table")
    stability.set_defaults(func=_cmd_stability)
    bench = sub.add_parser("bench", help="every benchmark: kernels, solution, scenes, start-up")
    bench.add_argument("--json", default="bench.json", help="where to write the figures")
    bench.add_argument("--quick", action="store_true", help="small sizes only")
    bench.set_defaults(func=_cmd_bench)
    return parser


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        if argv[:1] == ["table"]:  # its own parser, with options taken from analysis
            args = argparse.Namespace(func=_cmd_table, rest=argv[1:])
        else:
            args = build_parser().parse_args(argv)
    except SystemExit as done:  # --help, --version, or a usage error (one line, status 2)
        return done.code
    try:
        return args.func(args)
    except Exception as err:
        if isinstance(err, RunInterrupted):
            print(f"chemotaxis: {err}", file=sys.stderr)
            return err.exit_code
        if "gel_errors" in sys.modules and isinstance(err, sys.modules["gel_errors"].WriteError):
            print(f"chemotaxis: write failed: {err}", file=sys.stderr)
            return sys.modules["gel_errors"].WRITE_FAILED_STATUS
        if not _expected_error(err):
            raise
        kind = "numerical stop" if isinstance(err, RuntimeError) else "bad input"
        print(f"chemotaxis: {kind}: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
