"""Named problems: the shipped problem files and any folders the user adds.

Search order: the folders in ``MOUNTOPT_PROBLEM_PATH`` (``os.pathsep``-separated), the
problems installed with the package (``mountopt.problems``), and, when running from a source
checkout without installing, the checkout's ``problems/`` folder.
"""

from __future__ import annotations

import importlib.resources
import os
from pathlib import Path

__all__ = ["ENV_VAR", "find_problem", "problem_dirs", "shipped_problems"]

ENV_VAR = "MOUNTOPT_PROBLEM_PATH"


def problem_dirs() -> list[Path]:
    """Folders searched for named problems, first match wins."""
    dirs = [Path(p) for p in os.environ.get(ENV_VAR, "").split(os.pathsep) if p]
    try:
        installed = importlib.resources.files("mountopt.problems")
        dirs.append(Path(str(installed)))
    except ModuleNotFoundError:
        pass
    checkout = Path(__file__).resolve().parents[2] / "problems"
    dirs.append(checkout)
    unique: list[Path] = []
    for d in dirs:
        if d.is_dir() and d.resolve() not in [u.resolve() for u in unique]:
            unique.append(d)
    return unique


def shipped_problems() -> dict[str, Path]:
    """All named problems, ``{name: path}``, sorted by name."""
    found: dict[str, Path] = {}
    for d in problem_dirs():
        for p in sorted(d.glob("*.toml")):
            found.setdefault(p.stem, p)
    return dict(sorted(found.items()))


def find_problem(name: str) -> Path | None:
    """Path of the named problem, or ``None``."""
    return shipped_problems().get(name)
