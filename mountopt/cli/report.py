"""``mountopt report PROBLEM --out report.html``: one self-contained HTML page of a design."""

from __future__ import annotations

import argparse
import sys

from mountopt.cli.options import add_band_arguments, band_from_args, cli_names

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "report",
        help="one self-contained HTML page: data, modes, forces, deflection, Monte Carlo, ...",
        description="A design review page (inline images, no network): the problem data, "
        "modes and energy decoupling, mount forces, static deflection, roll axes, a Monte "
        "Carlo of the rates, the forced response when the problem has excitations, and a "
        "comparison with --compare.",
    )
    p.add_argument("problem", help="problem file path, or a shipped problem's name")
    p.add_argument("--compare", metavar="NEW.toml", help="a redesign to compare with")
    add_band_arguments(p, "frequencies against it, its Monte Carlo probability")
    p.add_argument(
        "--samples",
        type=int,
        default=2000,
        help="Monte Carlo samples (default 2000; 0: none)",
    )
    p.add_argument(
        "--tolerance",
        nargs="+",
        action="extend",
        metavar="NAME=VALUE",
        help="Monte Carlo tolerances as analyze's: stiffness=PCT (default 15), position=M, "
        "orientation=DEG",
    )
    p.add_argument(
        "--distribution",
        default="uniform",
        help="uniform within +-tolerance (default) or normal (std = tolerance)",
    )
    p.add_argument("--seed", type=int, default=0, help="Monte Carlo seed (default 0)")
    p.add_argument(
        "--at",
        metavar="CASE",
        help="operating point of mounts with force-deflection curves: the equilibrium under "
        "this load case (default gravity, the weight)",
    )
    p.add_argument("--out", required=True, metavar="REPORT.html", help="the page to write")
    p.add_argument("--force", action="store_true", help="overwrite REPORT.html")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from mountopt.errors import DesignError, check_count, check_seed
    from mountopt.io.atomic import check_writable, write_text_atomic
    from mountopt.io.problem_file import load_problem
    from mountopt.plotting.report import build_report

    if not args.out.lower().endswith((".html", ".htm")):
        raise DesignError(f"{args.out}: a report is an .html file")
    if args.samples:  # 0: no Monte Carlo
        check_count("--samples", args.samples, 10_000_000, "a report needs far fewer", minimum=0)
    check_seed(args.seed)
    check_writable(args.out, overwrite=args.force)
    system = load_problem(args.problem)
    band = band_from_args(args, system)
    compare = load_problem(args.compare) if args.compare else None
    from mountopt.cli.analyze import tolerances_from_args

    page = build_report(
        system,
        compare=compare,
        band=band,
        samples=args.samples,
        seed=args.seed,
        tolerances=tolerances_from_args(args),
        names=cli_names(),
        at=args.at,
    )
    write_text_atomic(args.out, page, overwrite=args.force)
    print(f"wrote {args.out} ({len(page) // 1024} KiB)", file=sys.stderr)
    return 0
