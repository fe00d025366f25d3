"""``mountopt analyze PROBLEM``: the modal analysis as tables or JSON."""

from __future__ import annotations

import argparse
import json

from mountopt.cli.options import add_band_arguments, band_from_args
from mountopt.cli.tables import heading
from mountopt.cli.text_table import frame_text

__all__ = ["add_parser", "format_analysis", "run", "tolerances_from_args"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "analyze",
        help="natural frequencies, mode shapes, energy, mount forces, static deflection",
        description="Modal analysis of a problem file (path or shipped name), "
        "like ENGSIM's Table 2.",
    )
    p.add_argument(
        "problem", help="problem file path, or a shipped problem's name (see `mountopt problems`)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    add_band_arguments(p, "the Monte Carlo gives the probability of a frequency in it")
    p.add_argument(
        "--tolerance",
        nargs="+",
        action="extend",
        metavar="NAME=VALUE",
        help="Monte Carlo tolerances: stiffness=PCT (default 15), position=M, orientation=DEG",
    )
    p.add_argument(
        "--distribution",
        default="uniform",
        help="Monte Carlo draws: uniform within +-tolerance (default) or normal (std = tolerance)",
    )
    p.add_argument(
        "--correlation",
        nargs="+",
        metavar="stiffness=RHO",
        help="with --band: the reliability check (as optimize --variant reliability verifies "
        "it) with every pair of rates correlated by RHO",
    )
    p.add_argument(
        "--covariance",
        metavar="FILE",
        help="with --band: the reliability check with the model's own uncertainty, the "
        "covariance file mountopt update writes (alone, or with --tolerance)",
    )
    p.add_argument(
        "--samples",
        type=int,
        default=100_000,
        help="Monte Carlo samples (default 100000; 0 skips the Monte Carlo)",
    )
    p.add_argument("--seed", type=int, default=0, help="Monte Carlo seed (default 0)")
    p.add_argument(
        "--at",
        metavar="CASE",
        help="operating point of mounts with force-deflection curves: the equilibrium under "
        "this load case (default gravity, the weight)",
    )
    p.set_defaults(run=run)


def _fixed(digits: int):
    return lambda v: f"{v:.{digits}f}"


def _by_mode(columns: dict, digits: int) -> str:
    """A table with one row per mode (1..6) from named columns of six values."""
    return frame_text(
        [(k, list(v)) for k, v in columns.items()],
        list(range(1, 7)),
        index_names=["mode"],
        float_format=_fixed(digits),
    )


def _modes_table(values, index: list, index_names: list, digits: int) -> str:
    """Rows (DOF, or mount and axis) by mode columns 1..n, as pandas lays them out."""
    return frame_text(
        [(k + 1, values[:, k].tolist()) for k in range(values.shape[1])],
        index,
        index_names=index_names,
        columns_name="mode",
        float_format=_fixed(digits),
    )


def format_analysis(result, extras: dict | None = None) -> str:
    """The analysis as readable text tables (``extras``: roll axes, Monte Carlo).

    Written from the analysis' arrays, without pandas (whose import alone is most of the
    command's time); the layout is pandas' ``to_string``.
    """
    import numpy as np

    from mountopt.model.system import DOF_LABELS, MOUNT_AXES

    system = result.system
    out = [f"{system.title or system.name}  ({system.name})"]
    if system.source:
        out.append(f"source: {system.source}")
    out.append(f"mass {system.body.mass:g} kg, {len(system.mounts)} mounts; {result.rates_used}")
    op = result.operating_point
    if op is not None and not op.is_linear:
        out.append(op.description)

    share = result.energy_percent.max(axis=0)
    names = [system.dof_names[DOF_LABELS[d]] for d in result.dominant_index]
    freq = frame_text(
        [
            (k + 1, [f"{f:.2f}", names[k], f"{share[k]:.0f} %"])
            for k, f in enumerate(result.frequencies)
        ],
        ["f (Hz)", "dominant DOF", "energy share"],
        columns_name="mode",
    )
    out += [heading("Natural frequencies"), freq]
    out += [
        heading("Mode shapes (largest component = +1; translations in m, rotations in rad)"),
        _modes_table(result.normalized_modes, list(DOF_LABELS), ["dof"], 3),
    ]
    out += [
        heading("Kinetic energy distribution (% of each mode's kinetic energy)"),
        _modes_table(result.energy_percent, list(DOF_LABELS), ["dof"], 1),
    ]
    forces = result.normalized_mount_forces
    out += [
        heading("Normalised mount forces per mode (local axes; largest magnitude = 1)"),
        _modes_table(
            forces.reshape(-1, forces.shape[-1]),
            [(m, a) for m in system.mount_names for a in MOUNT_AXES],
            ["mount", "axis"],
            3,
        ),
    ]
    st = result.static
    g = system.body.gravity
    cg = dict(zip(DOF_LABELS, st.displacement, strict=True))
    out += [
        heading(f"Static deflection under gravity ({g[0]:g}, {g[1]:g}, {g[2]:g}) m/s^2"),
        "C.G. translation (mm): " + "  ".join(f"{d} {1e3 * cg[d]:+.3f}" for d in ("x", "y", "z")),
        "C.G. rotation (mrad):  "
        + "  ".join(f"{d} {1e3 * cg[d]:+.3f}" for d in ("rx", "ry", "rz")),
    ]
    out += [
        "",
        "Mount deflection and force along the mount's axes:",
        frame_text(
            [(k, v.tolist()) for k, v in st.readable_columns().items()],
            list(system.mount_names),
            index_names=["mount"],
            float_format=_fixed(2),
        ),
    ]
    total = float(np.linalg.norm(st.load[:3]))
    out.append(f"(the mount forces carry the weight, {total:.1f} N)")
    if op is not None and not op.is_linear:
        out += _equilibria(op.system, extras.get("equilibria") if extras else None)
    for case in system.load_cases if op is None or op.is_linear else ():
        from mountopt.analysis.static import static_deflection

        load = case.load_vector(system.body)
        sc = dict(
            zip(
                DOF_LABELS,
                static_deflection(
                    system, force=load[:3], moment=load[3:], name=case.name
                ).displacement,
                strict=True,
            )
        )
        out.append(
            f"load case {case.name}: C.G. (mm) "
            + " ".join(f"{d} {1e3 * sc[d]:+.3f}" for d in ("x", "y", "z"))
            + "  (mrad) "
            + " ".join(f"{d} {1e3 * sc[d]:+.3f}" for d in ("rx", "ry", "rz"))
        )
    extras = extras or {}
    axes = extras.get("roll_axes")
    if axes is not None:

        def vec(v) -> str:
            return "(" + ", ".join(f"{c:+.3f}" for c in v) + ")"

        out += [
            heading("Roll axes (crank axis " + vec(axes.crank_axis) + ")"),
            f"torque roll axis (J^-1 e):          {vec(axes.torque_roll_axis)}",
            f"elastic roll axis (K^-1 torque):    {vec(axes.elastic_axis)} through "
            f"{vec(1e3 * axes.elastic_axis_point)} mm from the C.G., "
            f"{axes.elastic_to_tra_deg:.2f} deg from the TRA",
            f"roll mode (most excited by crank torque): mode {axes.roll_mode}, axis "
            f"{vec(axes.roll_mode_axis)}, {axes.roll_mode_to_tra_deg:.2f} deg from the TRA",
        ]
    mc = extras.get("monte_carlo")
    if mc is not None:
        out += [
            heading(f"Monte Carlo: {mc.samples} samples, {mc.tolerances.describe()}"),
            _by_mode(mc.summary_columns(), 3),
        ]
        op = result.operating_point
        if op is not None and not op.is_linear:
            out.append(
                f"(the rates about the operating point, {op.case!r}: each sample's tangent "
                "rates vary, the equilibrium is not solved again per sample)"
            )
        if mc.band is not None:
            lo, hi = mc.clear_interval
            most = mc.most_often_in_band
            out += [
                f"probability that some frequency lies in {mc.band[0]:g}-{mc.band[1]:g} Hz: "
                f"{100 * mc.any_in_band_probability:.3f} %",
                "probability that every frequency lies outside it (reliability): "
                f"{100 * mc.clear_probability:.3f} % "
                f"(95 % interval {100 * lo:.3f}-{100 * hi:.3f} %)",
                "most often in the band: "
                + ("none" if most is None else f"mode {most[0]} ({100 * most[1]:.3f} % of draws)"),
            ]
        if mc.dominant_shares is not None:
            out += [
                "",
                "Energy share of each mode's dominant DOF across the samples (%):",
                _by_mode(mc.share_columns(), 1),
            ]
        sens = extras.get("sensitivity")
        if sens:
            from mountopt.analysis.montecarlo import descending_order

            # each mode's largest effect, largest first (sort, then the first row per mode)
            order = descending_order([r["delta_f_hz"] for r in sens])
            first: dict[int, dict] = {}
            for i in order:
                first.setdefault(sens[i]["mode"], sens[i])
            top = list(first.values())
            keys = ("mode", "mount", "group", "parameter", "delta_f_hz")
            out += [
                "",
                "Largest first-order effect of one tolerance on each mode:",
                frame_text(
                    [(k, [r[k] for r in top]) for k in keys],
                    float_format=_fixed(3),
                    show_index=False,
                ),
            ]
        check = extras.get("reliability")
        if check is not None:
            lo, hi = check.interval
            most = check.most_often_mode
            out += [
                "",
                heading(
                    f"Reliability: {check.samples} draws, {check.uncertainty}, seed {check.seed}"
                ),
                f"probability that every frequency lies outside {check.band[0]:g}-"
                f"{check.band[1]:g} Hz: {100 * check.probability:.3f} % (95 % interval "
                f"{100 * lo:.3f}-{100 * hi:.3f} %)",
                "most often in the band: "
                + (
                    "none"
                    if most is None
                    else f"mode {most} ({100 * check.mode_in_band[most - 1]:.3f} % of draws)"
                ),
            ]
        undefined = extras.get("sensitivity_undefined_modes", [])
        if undefined:
            out.append(
                f"(modes {', '.join(map(str, undefined))}: repeated frequencies have no "
                "first-order effect; the Monte Carlo above samples them)"
            )
    return "\n".join(out)


def _equilibria(system, equilibria=None) -> list[str]:
    """The C.G. and every mount's travel and force under every load case (curves), laid out
    as :func:`~mountopt.analysis.operating_point.cg_table` and ``travel_table`` print (no
    pandas)."""
    from mountopt.analysis.operating_point import ROTATIONS, load_case_equilibria

    equilibria = equilibria or load_case_equilibria(system)
    sols = [st.solution for st in equilibria.values() if st.solution is not None]
    steps = sorted({s.iterations for s in sols})
    cases = list(equilibria)
    x = {case: 1e3 * st.displacement for case, st in equilibria.items()}
    cg = [(f"{d} (mm)", [x[c][i] for c in cases]) for i, d in enumerate("xyz")]
    cg += [(f"{d} (mrad)", [x[c][3 + i] for c in cases]) for i, d in enumerate(ROTATIONS)]
    travel: dict[str, list] = {}
    index = []
    for case, st in equilibria.items():
        for name, values in st.readable_columns().items():
            travel.setdefault(name, []).extend(values.tolist())
        index += [(case, name) for name in system.mount_names]
    return [
        heading("Static equilibria on the force-deflection curves, every load case"),
        f"Newton with the exact tangent: {steps[0]}-{steps[-1]} steps, residuals at most "
        f"{max(s.residual for s in sols):.1e} N",
        "",
        "C.G. displacement:",
        frame_text(cg, cases, index_names=["case"], float_format=_fixed(3)),
        "",
        "Mount travel (mm) and force (N) along the mount's axes; bump stop: past the end of "
        "its curve's table (+ upper, - lower)",
        frame_text(
            list(travel.items()), index, index_names=["case", "mount"], float_format=_fixed(2)
        ),
    ]


def tolerance_values(
    args: argparse.Namespace, default: dict[str, float], *, warn: bool = False
) -> dict[str, float]:
    """``--tolerance`` as ``{kind: value}``, the stiffness as a fraction (``default``, in the
    flag's own units, where none is given); ``warn``: a value in an unlikely unit warns."""
    from mountopt.analysis.reliability import TOLERANCE_KINDS
    from mountopt.cli.options import parse_pairs, warn_unlikely_pairs

    values = parse_pairs(args.tolerance, "--tolerance", TOLERANCE_KINDS) or dict(default)
    if warn:
        warn_unlikely_pairs("--tolerance", values, TOLERANCE_KINDS)
    if "stiffness" in values:
        values["stiffness"] /= 100.0
    return values


def tolerances_from_args(args: argparse.Namespace):
    """``--tolerance`` and ``--distribution`` as
    :class:`~mountopt.analysis.montecarlo.Tolerances`."""
    from mountopt.analysis.montecarlo import Tolerances

    values = tolerance_values(args, {"stiffness": 15.0}, warn=True)
    return Tolerances.from_mapping({**values, "distribution": args.distribution})


def reliability_check(args: argparse.Namespace, system, band):
    """``--correlation``/``--covariance``: the probability of clearing the band under every
    uncertainty given (the tolerances as given, none by default), by the Monte Carlo that
    verifies a reliability redesign; None without either option."""
    from mountopt.analysis.reliability import ModelCovariance, Uncertainty, verify_reliability
    from mountopt.cli.options import parse_pairs
    from mountopt.errors import DesignError

    if args.correlation is None and args.covariance is None:
        return None
    if band is None:
        raise DesignError(
            "--correlation and --covariance give a reliability check: add --band LO HI"
        )
    if not args.samples:
        raise DesignError("--correlation and --covariance need draws: --samples N, not 0")
    tol = tolerance_values(args, {})  # as given: none by default (the Monte Carlo warned)
    corr = parse_pairs(args.correlation, "--correlation") or {}
    cov = None if args.covariance is None else ModelCovariance.from_file(args.covariance)
    uncertainty = Uncertainty.from_dict(
        {
            "tolerance": tol,
            "distribution": args.distribution,
            "correlation": corr,
            "covariance": None if cov is None else cov.to_dict(),
        }
    )
    uncertainty.check(system)
    return verify_reliability(system, uncertainty, band, samples=args.samples, seed=args.seed)


def run(args: argparse.Namespace) -> int:
    from mountopt.analysis.modal import analyze
    from mountopt.analysis.montecarlo import monte_carlo, tolerance_effects
    from mountopt.analysis.roll_axis import roll_axes
    from mountopt.errors import DesignError
    from mountopt.io.problem_file import load_problem

    given = load_problem(args.problem)
    band = band_from_args(args, given)
    result = analyze(given, at=args.at)
    # with curves: the linear system at the operating point (tangent rates), for the roll
    # axes and the Monte Carlo of its rates too
    system = result.system
    extras: dict = {}
    if given.has_curves:
        from mountopt.analysis.operating_point import load_case_equilibria

        extras["equilibria"] = load_case_equilibria(given)
    if system.body.crank_axis is not None:
        extras["roll_axes"] = roll_axes(system)
    if args.samples < 0:
        raise DesignError(f"--samples must not be negative, got {args.samples}")
    if args.samples:
        tol = tolerances_from_args(args)
        extras["monte_carlo"] = monte_carlo(
            system, tol, samples=args.samples, seed=args.seed, band=band
        )
        extras["sensitivity"], extras["sensitivity_undefined_modes"] = tolerance_effects(
            system, tol
        )
    check = reliability_check(args, system, band)
    if check is not None:
        extras["reliability"] = check
    if args.json:
        data = result.to_dict()
        if "equilibria" in extras:
            data["load_cases"] = {k: v.to_dict() for k, v in extras["equilibria"].items()}
        if "roll_axes" in extras:
            data["roll_axes"] = extras["roll_axes"].to_dict()
        if "monte_carlo" in extras:
            data["monte_carlo"] = extras["monte_carlo"].to_dict()
            data["tolerance_sensitivity"] = extras["sensitivity"]
            data["tolerance_sensitivity_undefined_modes"] = extras["sensitivity_undefined_modes"]
        if "reliability" in extras:
            data["reliability"] = extras["reliability"].to_dict()
        print(json.dumps(data, allow_nan=False))
    else:
        print(format_analysis(result, extras))
    return 0
