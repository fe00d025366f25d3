"""``mountopt analyze PROBLEM``: the modal analysis as tables or JSON."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pandas as pd

from mountopt.cli.tables import heading, table

__all__ = ["add_parser", "format_analysis", "run"]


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
    p.set_defaults(run=run)


def format_analysis(result) -> str:
    """The analysis as readable text tables."""
    system = result.system
    out = [f"{system.title or system.name}  ({system.name})"]
    if system.source:
        out.append(f"source: {system.source}")
    out.append(f"mass {system.body.mass:g} kg, {len(system.mounts)} mounts")

    dom = result.dominant_dof
    freq = pd.DataFrame(
        {
            "f (Hz)": result.frequencies_hz.map(lambda v: f"{v:.2f}"),
            "dominant DOF": dom["name"],
            "energy share": dom["energy_share_pct"].map(lambda v: f"{v:.0f} %"),
        }
    ).T
    out += [heading("Natural frequencies"), freq.to_string()]
    out += [
        heading("Mode shapes (largest component = +1; translations in m, rotations in rad)"),
        table(result.mode_shapes, 3),
    ]
    out += [
        heading("Kinetic energy distribution (% of each mode's kinetic energy)"),
        table(result.energy_distribution, 1),
    ]
    out += [
        heading("Normalised mount forces per mode (local axes; largest magnitude = 1)"),
        table(result.mount_forces, 3),
    ]
    st = result.static
    g = system.body.gravity
    cg = st.cg_displacement
    out += [
        heading(f"Static deflection under gravity ({g[0]:g}, {g[1]:g}, {g[2]:g}) m/s^2"),
        "C.G. translation (mm): " + "  ".join(f"{d} {1e3 * cg[d]:+.3f}" for d in ("x", "y", "z")),
        "C.G. rotation (mrad):  "
        + "  ".join(f"{d} {1e3 * cg[d]:+.3f}" for d in ("rx", "ry", "rz")),
    ]
    mounts = st.mounts
    defl = mounts.filter(like="deflection_") * 1e3
    defl.columns = [
        c.removeprefix("deflection_").removesuffix("_m") + " (mm)" for c in defl.columns
    ]
    force = mounts.filter(like="force_")
    force.columns = [c.removeprefix("force_").removesuffix("_N") + " (N)" for c in force.columns]
    out += [
        "",
        "Mount deflection and force along the mount's axes:",
        table(pd.concat([defl, force], axis=1), 2),
    ]
    total = float(np.linalg.norm(st.load[:3]))
    out.append(f"(the mount forces carry the weight, {total:.1f} N)")
    return "\n".join(out)


def run(args: argparse.Namespace) -> int:
    from mountopt.analysis.modal import analyze
    from mountopt.io.problem_file import load_problem

    result = analyze(load_problem(args.problem))
    if args.json:
        print(json.dumps(result.to_dict(), allow_nan=False))
    else:
        print(format_analysis(result))
    return 0
