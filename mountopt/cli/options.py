"""The command line's redesign options: one flag per field of the problem, parsed in one place.

``optimize`` and ``sweep`` share :func:`add_problem_arguments`; :func:`problem_options` turns
the parsed flags into :class:`~mountopt.optimize.problem.RedesignProblem` keywords (the
criteria included). Defaults are never written here: argparse gets ``None`` ("not given")
and the help's "default X" is read from the field that owns the default
(:meth:`RedesignProblem.default`); the ``--variant`` choices come from the variant registry,
the criteria's flags from the criteria themselves (:data:`mountopt.criteria.CLI_CRITERIA`,
each a :class:`~mountopt.optimize.flags.Flag` declared beside its criterion), and a
variant's own flags from the variant (``Variant.cli_flags``).

The registries live below the command line and import numpy: their arguments are added
when ``optimize`` or ``sweep`` is parsed (:func:`deferred`), so ``mountopt --version`` and
the other commands start without them.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from mountopt.errors import DesignError, Keyword
from mountopt.lazy import lazy_attributes

__all__ = [
    "add_band_arguments",
    "add_criteria_arguments",
    "add_flag",
    "add_problem_arguments",
    "band_from_args",
    "check_objective",
    "cli_names",
    "cli_spelling",
    "deferred",
    "problem_options",
    "variant_options",
    "warn_band",
]

#: What a unit on a pair's value may be (``--bound position=2mm``), per option and name.
GROUP_KINDS = {
    "position": "length",
    "orientation": "angle",
    "stiffness": "fraction",
    "rates": "fraction",
}
#: ``--objective``'s choices with ``--catalogue`` (``optimize``), beside clear-band's measures
#: of change: ``price`` the price variant (the cheapest parts), ``size`` the variant's own.
CATALOGUE_OBJECTIVES = ("price", "size")
#: Flags not spelled ``--`` plus the option's name (the summary's suggestions and the
#: errors' options use these too: :func:`cli_spelling`).
FLAG_NAMES = {
    "range_margin": "--margin-rpm",
    "measure_point": "--point",
    "frequency_hz": "--frequency",
    "overwrite": "--force",
    "scales": "--scale",
    "bounds": "--bound",
    "priors": "--prior",
    "operating_point": "--at",
}

# The parsers live with the flags (the criteria use them too); loaded on first use.
__getattr__, __dir__ = lazy_attributes(
    __name__,
    {
        "parse_pairs": "mountopt.optimize.flags",
        "warn_unlikely": "mountopt.optimize.flags",
        "warn_unlikely_pairs": "mountopt.optimize.flags",
        "DEFLECTION_KINDS": "mountopt.criteria.static",
        "TOLERANCE_KINDS": "mountopt.analysis.reliability",
    },
    globals(),
)


def deferred(p: argparse.ArgumentParser, add: Callable[[argparse.ArgumentParser], None]) -> None:
    """Add arguments when ``p`` is first used (parsed or asked for its help)."""
    defer = getattr(p, "defer", None)
    if defer is None:  # a plain ArgumentParser (a script's): at once
        add(p)
    else:
        defer(add)


def add_flag(group: Any, flag: Any) -> None:
    """A :class:`~mountopt.optimize.flags.Flag` as an argparse argument (default ``None``)."""
    kw: dict[str, Any] = {"help": flag.help_text.replace("%", "%%"), "default": None}
    if flag.type is None:
        kw["action"] = "store_true"
    else:
        kw["type"] = flag.type
        if flag.metavar is not None:
            kw["metavar"] = flag.metavar
        if flag.nargs == "+":
            kw.update(nargs="+", action="extend")
        elif flag.nargs is not None:
            kw["nargs"] = flag.nargs
        if flag.choices is not None:
            kw["choices"] = flag.choices
    group.add_argument(flag.name, dest=flag.dest, **kw)


def _problem_default(name: str) -> Any:
    from mountopt.optimize.problem import RedesignProblem

    return RedesignProblem.default(name)


def _choices(names: tuple[str, ...], helps: dict[str, str] | None = None) -> str:
    """``a (what a does), b (...) or c (...)``."""
    shown = [f"{n} ({helps[n]})" if helps and helps.get(n) else n for n in names]
    return shown[0] if len(shown) == 1 else ", ".join(shown[:-1]) + " or " + shown[-1]


def _variant_help() -> str:
    from mountopt.optimize.variants import VARIANTS

    helps = {name: v.help for name, v in VARIANTS.items()}
    return f"{_choices(VARIANTS.names(), helps)}; default {_problem_default('variant')}"


def add_band_arguments(p: Any, purpose: str) -> None:
    """``--band LO HI`` (Hz, or an engine speed range in rpm) and ``--order N``, which
    converts a speed range to Hz (:func:`band_from_args`)."""
    p.add_argument(
        "--band",
        nargs=2,
        metavar=("LO", "HI"),
        help=f"undesirable band in Hz, e.g. 9 13.5 ({purpose}); or an engine speed range, "
        "600rpm 750rpm, at --order",
    )
    p.add_argument(
        "--order",
        type=float,
        metavar="N",
        help="engine order of a --band in rpm: f = N rpm / 60 (default the order of the "
        "problem's excitations)",
    )


def band_from_args(args: argparse.Namespace, system: Any = None) -> tuple[float, float] | None:
    """The band in Hz from ``--band`` (Hz, or rpm at ``--order`` or at the order of the
    problem's excitations); with the system, a warning when it lies far from every natural
    frequency (:func:`~mountopt.model.plausibility.band_notes`)."""
    from mountopt.io.units import parse_frequency
    from mountopt.model.validate import check_band

    order = getattr(args, "order", None)
    if args.band is None:
        if order is not None:
            raise DesignError("--order converts a --band in rpm (--band 600rpm 750rpm --order 1)")
        return None
    parsed = [parse_frequency(v, "--band") for v in args.band]
    units = {u for _, u in parsed}
    if len(units) > 1:
        raise DesignError(f"--band {' '.join(args.band)}: give both ends in Hz or both in rpm")
    values = [v for v, _ in parsed]
    if units == {"rpm"}:
        n = _band_order(args, order, system)
        values = [v * n / 60.0 for v in values]
    elif order is not None:
        raise DesignError(f"--order converts a --band in rpm; --band {' '.join(args.band)} is Hz")
    band = check_band(values)
    if system is not None:
        warn_band(system, band)
    return band


def _band_order(args: argparse.Namespace, order: float | None, system: Any) -> float:
    """The engine order a --band in rpm is at: --order, or the problem's only one."""
    import sys

    from mountopt.model.plausibility import excitation_orders

    given = f"--band {' '.join(args.band)}"
    if order is not None:
        if not order > 0:
            raise DesignError(f"--order must be positive, got {order:g}")
        return order
    orders = {} if system is None else excitation_orders(system)
    if len(orders) == 1:
        ((n, names),) = orders.items()
        print(
            f"mountopt: note: {given} at engine order {n:g} (of {', '.join(names)}; "
            "--order sets another)",
            file=sys.stderr,
        )
        return n
    if orders:
        shown = ", ".join(f"{n:g}" for n in orders)
        raise DesignError(f"{given}: the excitations have orders {shown}: choose one with --order")
    raise DesignError(
        f"{given}: a speed is a frequency at an engine order: add --order N (f = N rpm / 60)"
    )


def warn_band(system: Any, band: tuple[float, float]) -> None:
    """A one-line warning per :func:`~mountopt.model.plausibility.band_notes` note, with
    the option that converts a speed."""
    import warnings

    from mountopt.errors import PlausibilityWarning
    from mountopt.model.plausibility import band_notes, excitation_orders

    at = "" if len(excitation_orders(system)) == 1 else " --order N"
    for note in band_notes(system, band):
        if "rpm?" in note:
            note += f" (--band {band[0]:g}rpm {band[1]:g}rpm{at} converts)"
        warnings.warn(note, PlausibilityWarning, stacklevel=2)


def add_problem_arguments(p: argparse.ArgumentParser, *, variant: bool = True) -> None:
    """Options shared by ``optimize`` and ``sweep``: band, design space, weights, starts."""
    from mountopt.model.design import DEFAULT_VARY
    from mountopt.optimize.options import SolverOptions

    p.add_argument("problem", help="problem file path or shipped problem name")
    add_band_arguments(p, "needed by penalty and clear-band; with force: clear it too")
    if variant:
        p.add_argument("--variant", default=None, help=_variant_help())
    p.add_argument(
        "--vary",
        nargs="+",
        action="extend",
        default=None,
        metavar="GROUP",
        help="groups that may change: position stiffness rates orientation "
        f"(default {' '.join(DEFAULT_VARY)}; rates = three factors per mount)",
    )
    p.add_argument(
        "--mounts",
        nargs="+",
        action="extend",
        metavar="NAME",
        help="mounts that may change (default all not marked fit = true: identified elements stay)",
    )
    p.add_argument(
        "--fix",
        nargs="+",
        action="extend",
        metavar="MOUNT.PARAM",
        help="hold coordinates at their start values: 1.x 3.theta_z 2.lateral, "
        "a mount's group (2.orientation) or a whole mount (2)",
    )
    p.add_argument(
        "--link-rates",
        nargs="+",
        action="extend",
        metavar="AXIS=AXIS",
        help="rates group: axes sharing one factor, e.g. lateral=fore_aft (a round bush)",
    )
    p.add_argument(
        "--deadband",
        type=float,
        default=None,
        metavar="A",
        help="dead band A of the size-of-change penalty, normalised units "
        f"(default {_problem_default('deadband'):g})",
    )
    p.add_argument(
        "--scale",
        nargs="+",
        action="extend",
        metavar="GROUP=VALUE",
        help="scale of one unit of change: position=0.01 (m) stiffness=0.1 rates=0.1 "
        "orientation=10 (deg)",
    )
    p.add_argument(
        "--bound",
        nargs="+",
        action="extend",
        metavar="GROUP=VALUE",
        help="hard limit on |change| per group, e.g. position=0.02 orientation=30",
    )
    p.add_argument(
        "--margin",
        type=float,
        default=None,
        metavar="HZ",
        help="clear-band: Hz to keep clear on both sides of the band "
        f"(default {_problem_default('margin'):g})",
    )
    from mountopt.optimize.problem import OBJECTIVES

    p.add_argument(
        "--objective",
        default=None,
        help=f"clear-band's measure of change: {_choices(OBJECTIVES)} "
        f"(default {_problem_default('objective')})"
        + (
            "; with --catalogue also price (the cheapest parts that meet every criterion and "
            "clear --band if given: the price variant; with --variant clear-band or price the "
            "same, other variants minimise their own objective and refuse it) or size (the "
            "variant's own objective, the default)"
            if variant
            else ""
        ),
    )
    a, b = _problem_default("weights")
    p.add_argument(
        "--weights",
        nargs=2,
        type=float,
        default=None,
        metavar=("A", "B"),
        help=f"penalty weights a (band) and b (size of change); default {a:g} {b:g} "
        "(weights sweeps keep a and vary b = ratio * a)",
    )
    p.add_argument(
        "--starts",
        type=int,
        default=None,
        metavar="N",
        help="multistart: the original design, then N-1 seeded random starts "
        "(default 1 for optimize, 5 per point for sweep)",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=None,
        help=f"seed of the random starts (default {SolverOptions.default('seed')})",
    )
    p.add_argument(
        "--max-size",
        type=float,
        metavar="S",
        help="limit on the size of change S (sum E^2, the clear-band objective's measure)",
    )
    from mountopt.model.curves import CURVE_FORMS

    p.add_argument(
        "--at",
        metavar="CASE",
        help="operating point of mounts with force-deflection curves: the modes at the "
        "equilibrium under this load case (default gravity, the weight)",
    )
    p.add_argument(
        "--curve-form",
        default=None,
        help=f"force-deflection curves in the NLP: {_choices(CURVE_FORMS)} "
        f"(default {_problem_default('curve_form')}: the PCHIP itself)",
    )
    add_response_arguments(p)
    add_criteria_arguments(p)
    if variant:
        add_variant_arguments(p)


def add_response_arguments(p: argparse.ArgumentParser) -> None:
    """The forced response in a redesign (the force variant and --max-force)."""
    from mountopt.optimize.response_block import STATISTICS

    r = p.add_argument_group("forced response (with [[excitations]] in the problem)")
    rng = r.add_mutually_exclusive_group()
    rng.add_argument("--rpm", nargs=2, type=float, metavar=("LO", "HI"), help="operating rpm range")
    rng.add_argument(
        "--frequency", nargs=2, type=float, metavar=("LO", "HI"), help="operating range (Hz)"
    )
    r.add_argument(
        "--measure",
        default=None,
        help="force variant: rss (all mount forces), resultant (support force), "
        "acceleration (of --point, default the C.G.) or mount:NAME; "
        f"default {_problem_default('measure')}",
    )
    r.add_argument("--point", nargs=3, type=float, metavar=("X", "Y", "Z"), help="for acceleration")
    statistics = tuple(s.replace("_", "-") for s in STATISTICS)
    r.add_argument(
        "--statistic",
        default=None,
        help=f"force variant: {_choices(statistics)} over the range; "
        f"default {_problem_default('statistic').replace('_', '-')}",
    )
    r.add_argument(
        "--grid-points",
        type=int,
        default=None,
        metavar="N",
        help="points of the NLP's operating grid "
        f"(default {_problem_default('grid_points')}; checked on a 10x finer grid)",
    )
    r.add_argument(
        FLAG_NAMES["range_margin"],
        "--range-margin",
        dest="range_margin",
        type=float,
        default=None,
        metavar="D",
        help="a speed tolerance: the operating range widened by D at both ends (rpm; Hz on a "
        "frequency axis), so no peak sits on an end with a resonance just past it "
        f"(default {_problem_default('range_margin')})",
    )
    r.add_argument("--excitation", metavar="NAME", help="one excitation (default all)")


def add_criteria_arguments(p: argparse.ArgumentParser) -> None:
    """Design criteria beyond the paper: every flag of :data:`~mountopt.criteria.CLI_CRITERIA`."""
    from mountopt.criteria import CLI_CRITERIA

    c = p.add_argument_group("design criteria (smooth constraints, checked on the final design)")
    for criterion in CLI_CRITERIA.values():
        for flag in criterion.cli:
            add_flag(c, flag)


def add_variant_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of the variants' own options (one group per variant that has some)."""
    from mountopt.optimize.variants import VARIANTS

    for name, v in VARIANTS.items():
        if v.cli_flags:
            g = p.add_argument_group(f"options of the {name} variant (--variant {name})")
            for flag in v.cli_flags:
                add_flag(g, flag)


def criteria_from_args(args: argparse.Namespace) -> list[Any]:
    """The design-criteria constraints the options ask for, in the registry's order."""
    from mountopt.criteria import CLI_CRITERIA

    out: list[Any] = []
    for criterion in CLI_CRITERIA.values():
        out.extend(criterion.from_cli({f.dest: getattr(args, f.dest) for f in criterion.cli}))
    return out


def variant_options(args: argparse.Namespace, chosen: str) -> dict[str, Any]:
    """The chosen variant's own options from its flags; another variant's flags are errors."""
    from mountopt.optimize.variants import VARIANTS

    out: dict[str, Any] = {}
    for name, v in VARIANTS.items():
        values = {f.dest: getattr(args, f.dest, None) for f in v.cli_flags}
        given = [f.name for f in v.cli_flags if values[f.dest] is not None]
        if name == chosen:
            out = v.options_from_cli(values)
        elif given:
            raise DesignError(f"{given[0]} is an option of --variant {name}")
    return out


def check_objective(objective: str, *, catalogue: bool) -> None:
    """Refuse an ``--objective`` the command does not have, naming the ones it has, as typed
    (clear-band's measures of change; with ``--catalogue`` also :data:`CATALOGUE_OBJECTIVES`).

    Examples
    --------
    >>> check_objective("price", catalogue=True)
    >>> check_objective("prize", catalogue=True)
    Traceback (most recent call last):
    ...
    mountopt.errors.DesignError: unknown --objective 'prize'; did you mean 'price'?
    """
    from mountopt.errors import did_you_mean
    from mountopt.optimize.problem import OBJECTIVES

    choices = OBJECTIVES + (CATALOGUE_OBJECTIVES if catalogue else ())
    if objective in choices:
        return
    hint = did_you_mean(objective, choices)
    if objective in CATALOGUE_OBJECTIVES:
        hint += f" ({objective} chooses catalogue parts: mountopt optimize --catalogue PARTS)"
    raise DesignError(f"unknown --objective {objective!r}{hint}")


def cli_spelling(
    parser: argparse.ArgumentParser | None = None, command: str | None = None
) -> Callable[[Keyword], str]:
    """How the command line spells the options a message names (:class:`Keyword`): the
    flag (:data:`FLAG_NAMES`), with its metavar where the message gives a value
    (``catalogue=...`` is ``--catalogue PARTS``; a switch, ``overwrite=True``, is
    ``--force``), a criterion as its first flag, and another command's option with its
    command (``mountopt sweep --force``). ``parser`` (the ``mountopt`` parser) gives the
    metavars of ``command``'s flags.

    Examples
    --------
    >>> spell = cli_spelling()
    >>> spell(Keyword("curve_form")), spell(Keyword("force", "True", command="sweep"))
    ('--curve-form', 'mountopt sweep --force')
    """

    def spell(keyword: Keyword) -> str:
        if keyword.criterion:
            return _criterion_flag(keyword.name)
        flag = FLAG_NAMES.get(keyword.name, "--" + keyword.name.replace("_", "-"))
        value = _literal(keyword.value)
        values = value if isinstance(value, list | tuple) else [value]
        if values and all(isinstance(v, str | int | float) and v is not True for v in values):
            flag += " " + " ".join(map(str, values))  # variant='price': --variant price
        elif keyword.value and value is not True:  # a placeholder: catalogue=..., band=(lo, hi)
            action = _flag_action(parser, keyword.command or command, flag)
            flag += "" if action is None or action.nargs == 0 else " " + _metavar(action)
        if keyword.command and keyword.command != command:
            flag = f"mountopt {keyword.command} {flag}"
        return flag

    return spell


def _literal(text: str) -> object:
    """A keyword's value as Python reads it (``True``, ``'price'``, ``['body']``); a
    placeholder (``...``, ``(lo, hi)``, ``[...]``) is ``None``."""
    import ast

    try:
        value = ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return None
    seq = value if isinstance(value, list | tuple) else [value]
    return None if any(v is Ellipsis for v in seq) else value


def _criterion_flag(name: str) -> str:
    """A criterion's first flag; one without flags (a variant's own) by its name in words."""
    from mountopt.criteria import CLI_CRITERIA

    criterion = CLI_CRITERIA.get(name)
    return (
        criterion.cli[0].name if criterion is not None and criterion.cli else name.replace("_", " ")
    )


def _flag_action(
    parser: argparse.ArgumentParser | None, command: str | None, flag: str
) -> argparse.Action | None:
    """The action of ``flag`` in ``command``'s parser (``None`` if it has none)."""
    for action in [] if parser is None else parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            sub = action.choices.get(command or "")
            if sub is not None:
                return next((a for a in sub._actions if flag in a.option_strings), None)
    return None


def _metavar(action: argparse.Action) -> str:
    """What ``--help`` shows after the flag: ``PARTS``, ``LO HI``."""
    metavar = action.metavar or action.dest.upper()
    if isinstance(metavar, tuple):
        return " ".join(metavar)
    return " ".join([metavar] * action.nargs) if isinstance(action.nargs, int) else metavar


def cli_names() -> Any:
    """How the command line spells the options a summary suggests (its flags)."""
    from mountopt.optimize.summary import Names

    spell = cli_spelling()
    robust = _criterion_flag("robust_clearance")
    return Names(
        option=lambda name: spell(Keyword(name)),
        variant=lambda name: f"--variant {name}",
        robust_stiffness=lambda x: f"{robust} {100 * x:g}",
    )


def problem_options(args: argparse.Namespace, system: Any = None) -> dict[str, Any]:
    """:class:`~mountopt.optimize.problem.RedesignProblem` keywords from the parsed flags
    (options not given are left out: the problem's defaults apply). With the start design
    (``system``), a band in rpm may take its excitations' order, and a band far from its
    natural frequencies warns."""
    from mountopt.optimize.flags import unit_checked_pairs

    out: dict[str, Any] = {
        "band": band_from_args(args, system),
        "mounts": args.mounts,
        "scales": unit_checked_pairs(args.scale, "--scale", GROUP_KINDS) or {},
        "bounds": unit_checked_pairs(args.bound, "--bound", GROUP_KINDS) or {},
        "fix": tuple(args.fix or ()),
        "link_rates": tuple(args.link_rates or ()),
        "constraints": tuple(criteria_from_args(args)),
        "max_size": args.max_size,
        "rpm": args.rpm,
        "frequency_hz": args.frequency,
        "measure_point": args.point,
        "excitation": args.excitation,
    }
    given = {
        "variant": getattr(args, "variant", None),
        "vary": None if args.vary is None else tuple(args.vary),
        "deadband": args.deadband,
        "margin": args.margin,
        "objective": args.objective,
        "weights": None if args.weights is None else tuple(args.weights),
        "measure": args.measure,
        "statistic": None if args.statistic is None else args.statistic.replace("-", "_"),
        "grid_points": args.grid_points,
        "range_margin": args.range_margin,
        "operating_point": args.at,
        "curve_form": args.curve_form,
    }
    if args.objective is not None:
        check_objective(args.objective, catalogue=hasattr(args, "catalogue"))
    out.update({k: v for k, v in given.items() if v is not None})
    if hasattr(args, "variant"):
        chosen = out.get("variant", _problem_default("variant"))
        own = variant_options(args, chosen)
        if own:
            out["variant_options"] = own
    return out
