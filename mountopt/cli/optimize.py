"""``mountopt optimize PROBLEM --band LO HI``: redesign the mounts, print paper-style tables."""

from __future__ import annotations

import argparse
import json
import math

import pandas as pd

from mountopt.cli.tables import heading, table
from mountopt.errors import DesignError

__all__ = ["add_design_arguments", "add_parser", "design_kwargs", "format_result", "run"]


def _group_values(pairs: list[str] | None, option: str) -> dict[str, float] | None:
    """Parse ``NAME=VALUE`` pairs (``--scale orientation=5``)."""
    if not pairs:
        return None
    out: dict[str, float] = {}
    for item in pairs:
        group, sep, value = item.partition("=")
        if not sep:
            raise DesignError(
                f"{option} expects NAME=VALUE pairs (e.g. orientation=5), got {item!r}"
            )
        try:
            out[group.strip()] = float(value)
        except ValueError:
            raise DesignError(f"{option} {group}: expected a number, got {value!r}") from None
    return out


def add_design_arguments(p: argparse.ArgumentParser, *, variant: bool = True) -> None:
    """Options shared by ``optimize`` and ``sweep``: band, design space, starts."""
    p.add_argument("problem", help="problem file path or shipped problem name")
    p.add_argument(
        "--band",
        nargs=2,
        type=float,
        required=True,
        metavar=("LO", "HI"),
        help="undesirable band in Hz, e.g. 9 13.5",
    )
    p.add_argument(
        "--variant",
        default="penalty",
        help="penalty (the paper's a F + b S) or clear-band "
        "(smallest change with every frequency outside the band); default penalty",
    )
    p.add_argument(
        "--vary",
        nargs="+",
        default=["position", "stiffness", "orientation"],
        metavar="GROUP",
        help="groups that may change: position stiffness orientation (default all)",
    )
    p.add_argument(
        "--mounts", nargs="+", metavar="NAME", help="mounts that may change (default all)"
    )
    p.add_argument(
        "--deadband",
        type=float,
        default=0.0,
        metavar="A",
        help="dead band A of the size-of-change penalty, normalised units (default 0)",
    )
    p.add_argument(
        "--scale",
        nargs="+",
        metavar="GROUP=VALUE",
        help="scale of one unit of change: position=0.01 (m) stiffness=0.1 orientation=10 (deg)",
    )
    p.add_argument(
        "--bound",
        nargs="+",
        metavar="GROUP=VALUE",
        help="hard limit on |change| per group, e.g. position=0.02 orientation=30",
    )
    p.add_argument(
        "--margin",
        type=float,
        default=0.0,
        metavar="HZ",
        help="clear-band: Hz to keep clear on both sides of the band (default 0)",
    )
    p.add_argument(
        "--objective",
        default="sum_squares",
        help="clear-band's measure of change: sum_squares (default) or size_penalty",
    )
    p.add_argument(
        "--starts",
        type=int,
        default=1,
        metavar="N",
        help="multistart: the original design, then N-1 seeded random starts (default 1)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the random starts (default 0)")
    if variant:
        p.add_argument(
            "--verbose", action="store_true", help="show IPOPT's banner and iteration log"
        )


def add_criteria_arguments(p: argparse.ArgumentParser) -> None:
    """Design criteria beyond the paper (:mod:`mountopt.criteria`)."""
    c = p.add_argument_group("design criteria (smooth constraints, checked on the final design)")
    c.add_argument(
        "--min-energy-share",
        type=float,
        metavar="PCT",
        help="every mode keeps at least PCT %% of its kinetic energy in its own DOF",
    )
    c.add_argument(
        "--robust-stiffness",
        type=float,
        metavar="PCT",
        help="stay clear of the band for every stiffness factor within +-PCT %% on "
        "every mount (all corners of the tolerance box and everything between)",
    )
    c.add_argument(
        "--robust-method",
        default="interval",
        help="interval (exact, default) or corners (one eigenproblem per corner)",
    )
    c.add_argument(
        "--window",
        nargs="+",
        metavar="DOF=LO:HI",
        help="the mode dominated by DOF lies in LO..HI Hz, e.g. z=7:8.5 rx=14:20",
    )
    c.add_argument(
        "--min-separation",
        type=float,
        metavar="HZ",
        help="adjacent natural frequencies at least HZ apart",
    )
    c.add_argument(
        "--max-deflection",
        nargs="+",
        metavar="KEY=VALUE",
        help="static deflection limits under gravity and the problem's load cases: "
        "x/y/z (m) and rx/ry/rz (deg) at the C.G., compression/lateral/fore_aft (m) "
        "at every mount",
    )
    c.add_argument(
        "--roll-axis-angle",
        type=float,
        metavar="DEG",
        help="elastic roll axis within DEG of the torque roll axis (needs crank_axis)",
    )


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "optimize",
        help="move natural frequencies out of a band by changing the mounts",
        description="Redesign mount positions, stiffnesses and orientations with IPOPT "
        "(exact derivatives). Every answer is re-checked with scipy's eigh.",
    )
    add_design_arguments(p)
    add_criteria_arguments(p)
    p.add_argument(
        "--weights",
        nargs=2,
        type=float,
        default=None,
        metavar=("A", "B"),
        help="penalty weights a (band) and b (size of change); default 1 0.01",
    )
    p.add_argument(
        "--out", metavar="NEW.toml", help="write the redesigned system as a problem file"
    )
    p.add_argument("--changes-csv", metavar="FILE.csv", help="write the table of changes as CSV")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    p.set_defaults(run=run)


def design_kwargs(args: argparse.Namespace) -> dict:
    """Keyword arguments shared by :func:`~mountopt.optimize.optimize` and ``sweep``."""
    from mountopt.optimize.solve import check_band

    check_band(args.band)
    return {
        "vary": args.vary,
        "mounts": args.mounts,
        "deadband": args.deadband,
        "scales": _group_values(args.scale, "--scale"),
        "bounds": _group_values(args.bound, "--bound"),
        "margin": args.margin,
        "objective": args.objective,
    }


def criteria_from_args(args: argparse.Namespace) -> list:
    """The design-criteria constraints the options ask for."""
    from mountopt import criteria

    out: list = []
    if args.min_energy_share is not None:
        out.append(criteria.MinEnergyShare(args.min_energy_share))
    if args.robust_stiffness is not None:
        out.append(criteria.RobustClearance(args.robust_stiffness / 100.0, args.robust_method))
    if args.window:
        windows = {}
        for item in args.window:
            dof, sep, rng = item.partition("=")
            lo, sep2, hi = rng.partition(":")
            if not sep or not sep2:
                raise DesignError(f"--window expects DOF=LO:HI (e.g. z=7:8.5), got {item!r}")
            try:
                windows[dof.strip()] = (float(lo), float(hi))
            except ValueError:
                raise DesignError(
                    f"--window {dof}: LO and HI must be numbers, got {rng!r}"
                ) from None
        out.append(criteria.FrequencyWindows(windows))
    if args.min_separation is not None:
        out.append(criteria.MinSeparation(args.min_separation))
    if args.max_deflection:
        out.append(
            criteria.StaticDeflectionLimits(_group_values(args.max_deflection, "--max-deflection"))
        )
    if args.roll_axis_angle is not None:
        out.append(criteria.RollAxisAlignment(args.roll_axis_angle))
    return out


def _fmt(v: float, unit: str) -> str:
    digits = {"m": 4, "N/m": 0}.get(unit, 2)
    return f"{round(v, digits) + 0.0:.{digits}f}"  # + 0.0: no "-0.00"


def format_result(result) -> str:
    """The redesign as readable tables (the paper's Tables 5-8)."""
    lo, hi = result.band
    space = result.space
    out = [
        f"Redesign of {result.initial.name} ({result.variant}, band {lo:g}-{hi:g} Hz; "
        f"vary {', '.join(space.vary)}; mounts {', '.join(space.mounts)}; {space.size} parameters)",
        f"status: {result.status} ({'success' if result.success else 'NOT a success'}): "
        + result.message,
    ]
    fr = result.frequencies
    rows = pd.DataFrame(
        {
            "initial (Hz)": fr["initial_hz"].map(lambda v: f"{v:.2f}"),
            "": fr["initial_in_band"].map(lambda b: "in band" if b else ""),
            "final (Hz)": fr["final_hz"].map(lambda v: f"{v:.3f}"),
            " ": fr["final_in_band"].map(lambda b: "in band" if b else ""),
        }
    )
    out += [heading("Natural frequencies (final: checked with eigh)"), rows.to_string()]
    out.append(
        f"\nband penalty F: {result.initial_F:.4g} -> {result.F:.4g}    "
        f"size of change S: {result.S:.4g}"
        + (
            f"    P = a F + b S = {result.P:.4g} (a={result.weights[0]:g}, b={result.weights[1]:g})"
            if result.variant == "penalty"
            else ""
        )
    )
    units = {"position": "m", "stiffness": "fraction", "orientation": "deg"}
    out.append(
        "largest changes: "
        + ", ".join(
            f"{g} {v * 1e3:.1f} mm"
            if g == "position"
            else f"{g} {100 * v:.2f} %"
            if g == "stiffness"
            else f"{g} {v:.2f} {units[g]}"
            for g, v in result.largest_changes.items()
        )
    )
    ch = result.changes.copy()
    shown = pd.DataFrame(
        {
            "mount": ch["mount"],
            "group": ch["group"],
            "parameter": ch["parameter"],
            "initial": [_fmt(v, u) for v, u in zip(ch["initial"], ch["unit"], strict=True)],
            "new value": [_fmt(v, u) for v, u in zip(ch["final"], ch["unit"], strict=True)],
            "change": [_fmt(v, u) for v, u in zip(ch["change"], ch["unit"], strict=True)],
            "unit": ch["unit"],
            "change %": ["" if math.isnan(v) else f"{v:+.2f} %" for v in ch["change_pct"]],
        }
    )
    out += [heading("New design parameters and changes"), shown.to_string(index=False)]
    if not result.constraints.empty:
        out += [
            heading("Design criteria (checked on the final design)"),
            table(result.constraints, 3, index=False),
        ]
    n_ok = int(result.starts["success"].sum())
    out.append(
        f"\n{len(result.starts)} starts, {n_ok} succeeded; best start {result.best_start}: "
        f"{result.iterations} IPOPT iterations, {1e3 * result.solve_time_s:.1f} ms "
        f"(all starts {result.total_time_s:.2f} s); "
        f"frequency check error {result.frequency_check_error_hz:.1e} Hz"
    )
    return "\n".join(out)


def run(args: argparse.Namespace) -> int:
    from mountopt.io.problem_file import load_problem
    from mountopt.optimize.solve import DEFAULT_WEIGHTS, optimize

    kwargs = design_kwargs(args)
    system = load_problem(args.problem)
    for path in (args.out, args.changes_csv):
        if path and not args.force:
            from pathlib import Path

            if Path(path).exists():
                raise FileExistsError(f"{path}: exists; pass --force to overwrite it")
    constraints = criteria_from_args(args)
    result = optimize(
        system,
        args.band,
        constraints=constraints,
        weights=tuple(args.weights) if args.weights else DEFAULT_WEIGHTS,
        starts=args.starts,
        seed=args.seed,
        raise_on_failure=False,
        variant=args.variant,
        verbose=args.verbose,
        **kwargs,
    )
    notes = []
    if args.out:
        if result.success:
            result.save(args.out, overwrite=args.force)
            notes.append(f"wrote {args.out}")
        else:
            notes.append(
                f"did not write {args.out}: the redesign is not a success ({result.status})"
            )
    if args.changes_csv:
        result.to_csv(args.changes_csv, overwrite=args.force)
        notes.append(f"wrote {args.changes_csv}")
    if args.json:
        print(json.dumps(result.to_dict(), allow_nan=False))
    else:
        print(format_result(result))
    for n in notes:
        print(n, file=__import__("sys").stderr)
    return 0 if result.success else 1
