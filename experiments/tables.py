"""``chemotaxis table KIND``: the tables of the Results page, printed from ensemble folders
(compacted or not).  Each kind's text is made in :mod:`analysis` (which reads datasets
only); this module is their command line:

* ``campaign``: the assembly rule's classes per seed, the outcome table, the classes
  against time, or two ensembles side by side (:mod:`analysis.campaign_report`);
* ``light``: the light's answers of turning rings, dark against lit
  (:mod:`analysis.light_table`);
* ``firing``: lags around the ring, the splay test and the split of the period
  (:mod:`analysis.firing_table`);
* ``screen``: the regime map of a screen, one row per point (:mod:`analysis.screen_table`).

It is imported only when a table is asked for (``chemotaxis --help`` stays quick); a
refusal is one line naming the option and what it allows, with exit status 2.
"""

from __future__ import annotations

from pathlib import Path

from analysis.assembly import AssemblyRule, make_rule
from analysis.campaign import SETTLE_LAG, SETTLED_NEEDED, TIMELINE_FIRST, TIMELINE_STEP
from analysis.firing import WINDOW as FIRING_WINDOW
from analysis.light_response import BEFORE, SETTLE
from experiments.parser import COUNT, SPAN, TIME, Parser, bounded

EXTENDED_HELP = "a folder that runs some seeds of a FOLDER further (repeatable)"


def _campaign(args) -> str:
    from analysis.campaign_report import check_extensions, folder_report, pair_report

    rule = make_rule(**{name: getattr(args, name) for name in AssemblyRule.names()})
    pair = args.compare or args.versus
    folders = list(pair or args.folders)
    if not folders:
        raise_usage(args, "give at least one FOLDER, or --compare A B, or --versus A B")
    if pair and args.folders:
        raise_usage(args, "give FOLDERs or a pair (--compare A B, --versus A B), not both")
    if args.fill_from and pair:
        raise_usage(args, "--fill-from goes with FOLDERs, not with a pair")
    check_extensions(folders, args.extended_by)
    if pair:
        return pair_report(*pair, rule, args.lag, same_seeds=bool(args.compare),
                           extensions=args.extended_by)
    return "\n\n".join(folder_report(folder, rule, args.lag, not args.no_timeline, args.figures,
                                     args.first, args.step, not args.no_old, args.need,
                                     args.extended_by, args.fill_from)
                       for folder in folders) + "\n"


def _light(args) -> str:
    from analysis.light_table import light_report

    if len(args.folders) < 2:
        raise_usage(args, "give the dark ensemble and at least one lit one")
    sets = [(args.t_on, args.folders)]
    for more in args.more:
        try:
            t_on = TIME(more[0])
        except Exception:
            raise_usage(args, f"--and: got {more[0]!r} first, allowed the set's t_on (a time "
                        ">= 0 in T0)")
        if len(more) != len(args.folders) + 1:
            raise_usage(args, f"--and: got {len(more) - 1} folders, allowed "
                        f"{len(args.folders)} (a dark ensemble and the lit ones in the first "
                        "set's order)")
        sets.append((t_on, more[1:]))
    return light_report(sets, args.before, args.settle)


def _firing(args) -> str:
    from analysis.campaign_report import check_extensions
    from analysis.firing_table import check_sampling, firing_report

    check_sampling(args.every, args.offset)
    check_extensions(args.folders, args.extended_by)
    return "\n".join(firing_report(folder, args.extended_by, args.window, args.every,
                                   args.offset, not args.no_seeds, args.onsets, args.activator)
                     for folder in args.folders)


def _screen(args) -> str:
    from analysis.screen_table import plot, point_rows, table
    from gel_errors import ParameterError

    for folder in args.folders:
        if not Path(folder).is_dir():
            raise ParameterError("folder", folder, "an ensemble folder (a point of the screen)")
    points = [(Path(f).name, point_rows(f, args.window)) for f in args.folders]
    text = table(points, args.window)
    if args.figure:
        plot(args.folders, args.figure)
    return text


def raise_usage(args, message: str):
    """A usage error of the kind's parser: one line, exit status 2."""
    args.parser.error(message)


def _span(p, flag: str, default: float, what: str) -> None:
    """An option that takes a span of time > 0 (T0), with its default in its help."""
    p.add_argument(flag, type=SPAN, default=default, metavar="T",
                   help=f"{what} (default {default:g} T0)")


def _add_campaign(sub):
    p = sub.add_parser("campaign", help="the assembly rule's classes per seed, the outcome "
                       "table and the classes against time, or two ensembles side by side",
                       description="Per ensemble folder: each seed's class by the assembly "
                       "rule at the end and --lag before (settled or not), the old rules "
                       "beside, the outcome table with its intervals, and the classes against "
                       "time; a folder of rows or colonies gets the N-gel rule.")
    p.add_argument("folders", nargs="*", metavar="FOLDER", help="ensemble folders")
    p.add_argument("--compare", nargs=2, metavar=("A", "B"),
                   help="compare two ensembles of the same seeds, seed by seed (A: the larger dt)")
    p.add_argument("--versus", nargs=2, metavar=("A", "B"),
                   help="two ensembles of different scenes side by side (a wall scene against "
                        "the open box)")
    p.add_argument("--extended-by", action="append", default=[], metavar="DIR",
                   help=EXTENDED_HELP)
    p.add_argument("--fill-from", action="append", default=[], metavar="DIR",
                   help="a folder of the same scene whose replicas stand in for the seeds a "
                        "FOLDER lacks (failed or never run), named in a note with the "
                        "overrides that differ (repeatable)")
    p.add_argument("--need", type=COUNT, default=SETTLED_NEEDED, metavar="N",
                   help=f"settled replicas the campaign needs before it stops (default "
                        f"{SETTLED_NEEDED})")
    _span(p, "--lag", SETTLE_LAG, "a seed is settled when its class at the end is the one T "
          "before")
    _span(p, "--first", TIMELINE_FIRST, "the first window's end of the classes against time")
    _span(p, "--step", TIMELINE_STEP, "the step between the windows' ends")
    p.add_argument("--no-timeline", action="store_true", help="leave out the classes against time")
    p.add_argument("--no-old", action="store_true", help="leave out the old rules' columns")
    p.add_argument("--figures", default=None, metavar="DIR",
                   help="folder for the classes-against-time figures (rows and colonies: "
                        "the clusters against time)")
    rule = p.add_argument_group("the rule's thresholds (analysis.assembly; each checked)")
    defaults = AssemblyRule()
    for name in AssemblyRule.names():
        value = getattr(defaults, name)
        kind = "an integer" if isinstance(value, int) else "a number"
        rule.add_argument("--" + name.replace("_", "-"), default=value,
                          type=bounded(type(value), lambda x: True, kind),
                          help=f"default {value:g}")
    p.set_defaults(table=_campaign, parser=p)


def _add_light(sub):
    p = sub.add_parser("light", help="the light's answers of turning rings, dark against lit",
                       description="The dark ensemble, then lit ensembles of the same seeds "
                       "whose light goes on at --t-on: per seed the turn before and after the "
                       "light and its answer, the steady rule over the lit span, the counts, "
                       "and the paired (McNemar) test of each lit folder against the dark one.")
    p.add_argument("folders", nargs="+", metavar="FOLDER", help="the dark ensemble, then the lit ones")
    p.add_argument("--t-on", type=TIME, required=True, metavar="T",
                   help="when the light goes on (a time >= 0 in T0)")
    p.add_argument("--and", dest="more", action="append", nargs="+", default=[],
                   metavar="T_ON DARK LIT", help="another set of rings: its light's t_on, its "
                   "dark ensemble and its lit ones, in the first set's order (repeatable)")
    _span(p, "--before", BEFORE, "the span before the light that gives the rate before")
    _span(p, "--settle", SETTLE, "the span after the light left out of the rate after")
    p.set_defaults(table=_light, parser=p)


def _add_firing(sub):
    p = sub.add_parser("firing", help="lags around the ring, the splay test and the split of "
                       "the period, per seed and per class",
                       description="Per ensemble folder: each seed's class and its firing "
                       "pattern over the last --window T0, then per class the mean, spread and "
                       "range of each figure.")
    p.add_argument("folders", nargs="+", metavar="FOLDER", help="ensemble folders")
    p.add_argument("--extended-by", action="append", default=[], metavar="DIR",
                   help=EXTENDED_HELP)
    _span(p, "--window", FIRING_WINDOW, "the last span read")
    p.add_argument("--every", type=COUNT, default=1, metavar="N",
                   help="read every N-th record only (an integer >= 1)")
    p.add_argument("--offset", type=bounded(int, lambda k: k >= 0, "an integer >= 0"),
                   default=0, metavar="K",
                   help="the first record read, with --every (0 <= K < N)")
    p.add_argument("--no-seeds", action="store_true", help="only the class table")
    p.add_argument("--activator", action="store_true",
                   help="per replica that keeps mean_u: mean_u / mean_v at the troughs of "
                        "mean_v, and how long before them mean_u was lowest")
    p.add_argument("--onsets", action="store_true",
                   help="the earliest onset after a firing and the shortest cycle of any gel "
                        "over the whole runs")
    p.set_defaults(table=_firing, parser=p)


def _add_screen(sub):
    p = sub.add_parser("screen", help="the regime map of a screen, one row per point",
                       description="One row per point (an ensemble folder): R, its gathering "
                       "speed, the ring's state, the closed assembly and the assembly rule's "
                       "classes, the cost; with --figure, R against time per point.")
    p.add_argument("folders", nargs="+", metavar="FOLDER", help="the points' ensemble folders")
    _span(p, "--window", 2000.0, "the last window the states are read over")
    p.add_argument("--figure", default=None, metavar="PATH", help="draw R against time here")
    p.set_defaults(table=_screen, parser=p)


def build_parser(prog: str = "chemotaxis table") -> Parser:
    parser = Parser(prog=prog, description="The tables of the Results page, printed from "
                    "ensemble folders (compacted or not); reads datasets only.")
    sub = parser.add_subparsers(dest="kind", required=True, metavar="KIND",
                                parser_class=Parser)
    for add in (_add_campaign, _add_light, _add_firing, _add_screen):
        add(sub)
    return parser


def run(argv) -> int:
    """Parse ``argv`` (after ``chemotaxis table``), print the table; the exit status."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as done:  # --help, or a usage error (one line, status 2)
        return done.code
    try:
        print(args.table(args))
    except SystemExit as done:  # a usage error found after parsing
        return done.code
    return 0
