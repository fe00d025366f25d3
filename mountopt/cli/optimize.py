"""``mountopt optimize PROBLEM --band LO HI``: redesign the mounts, print paper-style tables."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable

from mountopt.cli.options import add_problem_arguments, cli_names, deferred, problem_options
from mountopt.cli.tables import heading

__all__ = [
    "add_parser",
    "cli_message",
    "format_result",
    "rounding_steps",
    "run",
    "write_outputs",
    "written_on_grid",
]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "optimize",
        help="move natural frequencies out of a band by changing the mounts",
        description="Redesign mount positions, stiffnesses and orientations with IPOPT "
        "(exact derivatives). Every answer is re-checked with LAPACK's eigh.",
    )
    p.set_defaults(run=run)
    deferred(p, _arguments)


def _arguments(p: argparse.ArgumentParser) -> None:
    from mountopt.optimize.options import SolverOptions, iteration_cap_note

    add_problem_arguments(p)
    p.add_argument("--verbose", action="store_true", help="show IPOPT's banner and iteration log")
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="worker processes for the starts (default: all cores)",
    )
    p.add_argument(
        "--compile",
        action="store_true",
        help="compile the NLP with the system C compiler (cached on disk: once per machine)",
    )
    from mountopt.optimize.response_block import AUTO_FORM, FORMS

    p.add_argument(
        "--response-form",
        choices=(AUTO_FORM, *FORMS),
        default=None,
        help="the forced response in the NLP: modal (explicit in the modes; exact with one "
        "loss factor and nothing else damping or frequency-dependent), lifted, symbolic; "
        f"default {SolverOptions.default('response_form')}: modal where exact for the RSS, "
        "else lifted",
    )
    p.add_argument(
        "--max-iter",
        type=int,
        default=None,
        metavar="N",
        help=f"IPOPT iterations per start ({iteration_cap_note()})",
    )
    p.add_argument(
        "--out", metavar="NEW.toml", help="write the redesigned system as a problem file"
    )
    p.add_argument(
        "--round",
        nargs="+",
        action="extend",
        metavar="GROUP=STEP",
        help="the grid of the written design, checked again: position=0.5mm stiffness=1%% "
        "(of each rate) or stiffness=100 (N/m) orientation=0.5 (deg); "
        "default 0.01 mm, 1 N/m, 0.001 deg",
    )
    c = p.add_argument_group(
        "catalogue selection (choose each mount from a supplier's parts, proven optimal)"
    )
    c.add_argument(
        "--catalogue",
        metavar="PARTS",
        help="a catalogue file (.csv, .xlsx or .toml: part, compression, lateral, fore_aft, "
        "optional loss_factor, price, max_load; a TOML part may carry force-deflection "
        "curves, [parts.curve.compression]) or a shipped one's name (genset_parts, "
        "transverse_parts); each mount whose rates are free takes one part, --vary then names "
        "the groups that stay continuous (default none; with curve parts the geometry stays "
        "fixed); --objective price for the cheapest parts",
    )
    c.add_argument(
        "--same",
        nargs="+",
        action="extend",
        metavar="MOUNT=MOUNT",
        help="mounts that share a part, e.g. 1=2 3=4 (left and right)",
    )
    c.add_argument(
        "--gap",
        type=float,
        default=None,
        metavar="PCT",
        help="stop once the best design is within PCT %% of the search's lower bound "
        f"(default {100 * SolverOptions.default('gap'):g}: proven optimal)",
    )
    c.add_argument(
        "--max-nodes",
        type=int,
        default=None,
        metavar="N",
        help=f"nodes of the search at most (default {SolverOptions.default('max_nodes'):,}); "
        "a search stopped there before its --gap is gap_not_reached: the best set found, "
        "not a success (exit 1, not written)",
    )
    p.add_argument("--changes-csv", metavar="FILE.csv", help="write the table of changes as CSV")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")


def _fmt(v: float, unit: str) -> str:
    digits = {"m": 4, "N/m": 0}.get(unit, 2)
    return f"{round(v, digits) + 0.0:.{digits}f}"  # + 0.0: no "-0.00"


def cli_message(result) -> str:
    """The result's message with the options it suggests spelled as flags."""
    from mountopt.optimize.summary import message

    if result.facts is None:
        return result.message
    return message(result.problem, result.status, result.facts, cli_names())


def format_result(result) -> str:
    """The redesign as readable tables (the paper's Tables 5-8), from the result's facts.

    Written from the result's arrays and rows, without pandas (its import alone is a third
    of a one-start run); the layout is pandas' ``to_string``.
    """
    from mountopt.cli.text_table import frame_text, records_text
    from mountopt.optimize.summary import review_lines

    problem = result.problem
    out = [
        f"Redesign of {result.initial.name} ({problem.describe()})",
        f"status: {result.status} ({'success' if result.success else 'NOT a success'}): "
        + cli_message(result),
    ]
    f0, f1 = result.start_frequencies_hz, result.design.frequencies_hz
    band = problem.band

    def flag(f: float) -> str:
        return "in band" if band is not None and band[0] < f < band[1] else ""

    rows = frame_text(
        [
            ("initial (Hz)", [f"{v:.2f}" for v in f0]),
            ("", [flag(v) for v in f0]),
            ("final (Hz)", [f"{v:.3f}" for v in f1]),
            (" ", [flag(v) for v in f1]),
        ],
        list(range(1, len(f1) + 1)),
        index_names=["mode"],
    )
    out += [heading("Natural frequencies (final: checked with eigh)"), rows]
    penalty = f"band penalty F: {result.initial_F:.4g} -> {result.F:.4g}    " if band else ""
    out.append(
        f"\n{penalty}size of change S: {result.S:.4g}"
        + problem.variant_impl.penalties_text(problem, result.penalties)
    )
    r = result.response
    if r is not None:
        unit = "rpm" if r.axis == "rpm" else "Hz"
        lo, hi = problem.response_settings().range
        rss = f"peak RSS mount force {r.initial_peak_force_n:.4g} -> {r.peak_force_n:.4g} N"
        line = f"{rss} at {r.peak_at:g} {unit}"
        if r.label != "peak RSS mount force":
            line = f"{r.label}: {r.initial_value:.4g} -> {r.value:.4g} {r.unit}; {line}"
        how = (
            f"checked on {r.fine_points} points; NLP grid {r.nlp_points} points, "
            f"{r.refinements} refinements"
            if r.in_nlp
            else f"forced response of the problem's excitations, {r.fine_points} points"
        )
        out.append(f"{line} over {lo:g}-{hi:g} {unit} ({how})")
    out += review_lines(result, cli_names())
    shown_change = {
        "position": lambda v: f"{v * 1e3:.1f} mm",
        "stiffness": lambda v: f"{100 * v:.2f} %",
        "rates": lambda v: f"{100 * v:.2f} %",
        "orientation": lambda v: f"{v:.2f} deg",
    }
    out.append(
        "largest changes: "
        + ", ".join(f"{g} {shown_change[g](v)}" for g, v in result.largest_changes.items())
    )
    ch = result.change_rows()
    shown = [
        ("mount", [r["mount"] for r in ch]),
        ("group", [r["group"] for r in ch]),
        ("parameter", [r["parameter"] for r in ch]),
        ("initial", [_fmt(r["initial"], r["unit"]) for r in ch]),
        ("new value", [_fmt(r["final"], r["unit"]) for r in ch]),
        ("change", [_fmt(r["change"], r["unit"]) for r in ch]),
        ("unit", [r["unit"] for r in ch]),
        (
            "change %",
            ["" if math.isnan(r["change_pct"]) else f"{r['change_pct']:+.2f} %" for r in ch],
        ),
        ("bound", [r["at_bound"] for r in ch]),
    ]
    out += [
        heading("New design parameters and changes"),
        frame_text(shown, show_index=False),
    ]
    if result.constraint_rows:
        out += [
            heading("Design criteria (checked on the final design)"),
            records_text(
                result.constraint_rows, float_format=lambda v: f"{v:.3f}", show_index=False
            ),
        ]
    if result.initial.has_curves:
        from mountopt.analysis.operating_point import travel_comparison
        from mountopt.cli.tables import table

        out += [
            heading(
                "Travel on the force-deflection curves, every load case (Newton, exact curves)"
            ),
            table(travel_comparison(result.initial, result.final), 2),
        ]
    stats = result.stats
    search = result.facts.extra.get("catalogue") if result.facts is not None else None
    if search and search.get("exact"):
        out.append(
            f"\nno NLP: {search['exact']['evaluated']:,} combinations evaluated exactly in "
            f"{stats.solve_time_s:.2f} s (all {stats.total_time_s:.2f} s); frequency check "
            f"(a second eigensolve) error {result.design.frequency_check_error_hz:.1e} Hz"
        )
        return "\n".join(out)
    out.append(
        f"\n{stats.n_starts} starts, {stats.n_success} succeeded; best start {stats.best_start}: "
        f"{stats.iterations} IPOPT iterations, {1e3 * stats.solve_time_s:.1f} ms "
        f"(all starts {stats.total_time_s:.2f} s); "
        f"frequency check error {result.design.frequency_check_error_hz:.1e} Hz"
    )
    return "\n".join(out)


def run(args: argparse.Namespace) -> int:
    from mountopt.io.problem_file import load_problem
    from mountopt.optimize.problem import RedesignProblem, warn_ignored
    from mountopt.optimize.solver import optimize

    system = load_problem(args.problem)
    options = problem_options(args, system)
    catalogue_options(args, options)
    steps = rounding_steps(args.round)
    problem = RedesignProblem(system, **options)
    warn_ignored(problem, options, cli_names())  # spelled as flags (optimize() would not)
    if args.round and not args.out:  # a command-line option: not the problem's to name
        import warnings

        from mountopt.errors import IgnoredOptionWarning

        warnings.warn(
            "--round is ignored: it is the grid of the written design (--out NEW.toml writes one)",
            IgnoredOptionWarning,
            stacklevel=1,
        )
    from mountopt.io.atomic import check_writable

    for path in (args.out, args.changes_csv):
        if path:
            check_writable(path, overwrite=args.force)  # before the solve, not after it
    from mountopt.optimize.parallel import cores

    given = {
        "max_iter": args.max_iter,
        "starts": args.starts,
        "seed": args.seed,
        "gap": None if args.gap is None else args.gap / 100.0,
        "max_nodes": args.max_nodes,
        "response_form": args.response_form,
    }
    solver = {k: v for k, v in given.items() if v is not None}
    result = optimize(
        problem,
        raise_on_failure=False,
        verbose=args.verbose,
        jobs=cores() if args.jobs is None else args.jobs,
        compile=True if args.compile else None,
        **solver,
    )
    # the written design is on a grid, checked again (and reported) before it is written
    rounded = result.rounded(steps) if args.out and result.success else None
    # the result reaches the user first: a write that fails afterwards loses nothing
    if args.json:
        data = {**result.to_dict(), "message": cli_message(result)}
        if rounded is not None:
            data["rounded"] = rounded.to_dict()
        print(json.dumps(data, allow_nan=False))
    else:
        print(format_result(result))
    sys.stdout.flush()
    writes = []
    rounding_failed = False
    if args.out:
        if rounded is not None:
            write = written_on_grid(rounded, bool(steps), args.out, quiet=args.json)
            if write is None:
                rounding_failed = True
            else:
                grid = rounded if write else False
                writes.append(
                    (args.out, lambda: result.save(args.out, overwrite=args.force, rounded=grid))
                )
        else:
            print(
                f"did not write {args.out}: the redesign is not a success ({result.status})",
                file=sys.stderr,
            )
    if args.changes_csv:
        writes.append(
            (args.changes_csv, lambda: result.to_csv(args.changes_csv, overwrite=args.force))
        )
    failed = write_outputs(writes)
    if failed:
        return 2
    return 0 if result.success and not rounding_failed else 1


def catalogue_options(args: argparse.Namespace, options: dict) -> None:
    """``--catalogue``, ``--same`` and ``--objective price|size`` into the problem's options
    (``--objective price`` is the price variant, alone or with ``--variant clear-band`` (a
    band then needed) or ``price``; ``size`` the variant's own objective)."""
    from mountopt.cli.options import CATALOGUE_OBJECTIVES
    from mountopt.errors import DesignError

    objective = options.get("objective")
    if not args.catalogue:
        for flag, given in (
            ("--same", args.same),
            ("--gap", args.gap),
            ("--max-nodes", args.max_nodes),
        ):
            if given is not None:
                raise DesignError(f"{flag} chooses among catalogue parts: give --catalogue PARTS")
        if objective in CATALOGUE_OBJECTIVES:
            raise DesignError(
                f"--objective {objective} chooses catalogue parts: give --catalogue PARTS"
            )
        return
    from mountopt.io.catalogue import read_catalogue

    options["catalogue"] = read_catalogue(args.catalogue)
    options["same"] = tuple(args.same or ())
    if objective == "size":
        options.pop("objective")
    elif objective == "price":
        # the price variant is clear-band with the parts' price as its objective (a band, if
        # given, cleared): --variant clear-band or price say the same; the others refuse it
        from mountopt.optimize.variants import get_variant

        options.pop("objective")
        variant = options.get("variant")
        # a variant whose objective is the measure of change (clear-band) takes the price
        # in its place; the others minimise their own objective
        chosen = None if variant is None else get_variant(variant)
        if chosen is not None and not (chosen.uses_objective or chosen.requires_catalogue):
            raise DesignError(
                f"--objective price is the price variant (the cheapest parts, a band cleared "
                f"if given; --variant clear-band or price with it mean the same); --variant "
                f"{variant} minimises its own objective: choose one"
            )
        if chosen is not None and chosen.uses_objective and options.get("band") is None:
            raise DesignError(
                "--variant clear-band --objective price clears a band at the least price: "
                "give --band LO HI (or drop --variant: the cheapest parts, no band)"
            )
        options["variant"] = "price"


def written_on_grid(
    rounded,
    explicit: bool,
    out: str,
    quiet: bool = False,
    met: str = "every criterion met",
    fix: str = "a finer --round, or --margin",
) -> bool | None:
    """Whether a design is written on its grid (True), as found (False) or not at all (None),
    said in one line: the default grid only tidies the file, so a design on an active limit
    that not even 0.001 deg leaves alone is written as found; a grid given with ``--round``
    that breaks a criterion is not written (``optimize --out`` and ``pick --out``)."""
    from mountopt.optimize.result import grid_note, rounding_label

    if rounded.ok:
        if not quiet:  # part of the result (in --json: its "rounded" entry)
            print(grid_note(rounded, written=True, met=met))
            sys.stdout.flush()
        return True
    if not explicit:
        print(grid_note(rounded, written=False), file=sys.stderr)
        return False
    print(
        f"did not write {out}: rounded to {rounding_label(rounded.steps)} the design fails "
        f"{'; '.join(rounded.violations)} ({fix})",
        file=sys.stderr,
    )
    return None


def rounding_steps(items: list[str] | None) -> dict[str, object]:
    """``--round position=0.5mm stiffness=1% orientation=0.5`` as a rounding grid."""
    from mountopt.cli.options import parse_pairs
    from mountopt.errors import DesignError, did_you_mean

    if not items:
        return {}
    kinds = {"position": "length", "orientation": "angle", "stiffness": "fraction"}
    for name in (i.partition("=")[0].strip() for i in items):
        if name not in kinds:
            raise DesignError(f"--round: unknown group {name!r}" + did_you_mean(name, kinds))
    relative = {i.partition("=")[0].strip() for i in items if i.strip().endswith("%")}
    values = parse_pairs(items, "--round", kinds) or {}
    steps: dict[str, object] = {}
    for name, v in values.items():
        if not v > 0:
            raise DesignError(f"--round {name}: the step must be positive, got {v:g}")
        if name == "stiffness":
            steps[name] = ("relative", v) if name in relative else ("absolute", v)
        else:
            steps[name] = v
    return steps


def write_outputs(writes: list[tuple[str, Callable[[], object]]]) -> bool:
    """Run each write; an OS error is one line naming the file, the others still run."""
    from mountopt.cli.errors import os_error_line

    failed = False
    for path, write in writes:
        try:
            write()
        except OSError as exc:
            failed = True
            print(f"mountopt: error: could not write {os_error_line(exc, path)}", file=sys.stderr)
        else:
            print(f"wrote {path}", file=sys.stderr)
    return failed
