"""Which code data may name: the allow-list for criteria and variants read from text.

A redesign problem travels as JSON (to worker processes, Dask, and into a sweep's
``.meta.json``), naming each criterion by its import path (``module:Class``) and a variant
of the user's by its module. Data never decides which code runs: a module named by data is
imported only if it is trusted, and that is checked before anything is imported. Trusted
are:

* mountopt's own criteria and variants (modules under ``mountopt.criteria`` and
  ``mountopt.optimize``);
* modules the user names: ``--criteria-module MODULE`` on the command line,
  :func:`trust_module` in Python (a package trusts its submodules);
* the modules of criteria and variants the user's own code gives mountopt (a criterion
  object in ``constraints=``, a class registered with ``@register_variant``): that code
  runs already.

Worker processes get the trusted names with their work, from the process that checked them
(:func:`trusted_modules`), never from the data.

Examples
--------
>>> is_trusted("mountopt.criteria.decoupling"), is_trusted("this")
(True, False)
>>> check_trusted("evilmod", "criterion 'evilmod:X'")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
mountopt.errors.DesignError: criterion 'evilmod:X': module 'evilmod' is not trusted, so not ...
"""

from __future__ import annotations

from collections.abc import Iterable

from mountopt.errors import DesignError

__all__ = ["check_trusted", "is_trusted", "trust_module", "trusted_modules"]

#: mountopt's own packages that hold criteria and variants.
OWN_PACKAGES = ("mountopt.criteria", "mountopt.optimize")

_TRUSTED: dict[str, None] = {}  # the user's, in the order given


def _parts(name: object) -> list[str] | None:
    """The dotted parts of a module name, or None if it is not one."""
    if not isinstance(name, str) or not name or len(name) > 200:
        return None
    parts = name.split(".")
    return parts if all(p.isidentifier() for p in parts) else None


def _under(parts: list[str], package: str) -> bool:
    """``parts`` is ``package`` or a module inside it (never its ``__main__`` and the like:
    a submodule named by data must be an ordinary one)."""
    root = package.split(".")
    if parts[: len(root)] != root:
        return False
    return not any(p.startswith("__") for p in parts[len(root) :])


def is_trusted(module: object) -> bool:
    """Whether data may name ``module`` (see the module docs)."""
    parts = _parts(module)
    if parts is None:
        return False
    return any(_under(parts, p) for p in (*OWN_PACKAGES, *_TRUSTED))


def check_trusted(module: object, what: str) -> None:
    """Refuse (before any import) a module that data may not name; ``what`` names the entry."""
    if is_trusted(module):
        return
    if _parts(module) is None:
        raise DesignError(f"{what}: {module!r} is not a module name")
    raise DesignError(
        f"{what}: module {module!r} is not trusted, so not imported (data may name only "
        "mountopt's criteria and variants and modules you name; if it is code you trust: "
        f"--criteria-module {module}, in Python mountopt.trust_module({module!r}))"
    )


def trust_module(*names: str, what: str = "trust_module") -> None:
    """Let data (a sweep's metadata, a problem's JSON) name criteria and variants from these
    modules (and their submodules). Importing them stays the caller's choice: this only
    allows the names. ``what`` names the caller in the error for a name that is no module's
    (the command line's ``--criteria-module``).

    Examples
    --------
    >>> trust_module("mypkg.criteria")
    >>> is_trusted("mypkg.criteria.frequencies"), is_trusted("mypkg")
    (True, False)
    """
    for name in names:
        if _parts(name) is None:
            raise DesignError(f"{what}: {name!r} is not a module name (e.g. mypkg.criteria)")
    for name in names:
        _TRUSTED.setdefault(name, None)


def trusted_modules() -> tuple[str, ...]:
    """The user's trusted modules (for worker processes: they trust what their parent did)."""
    return tuple(_TRUSTED)


def trust_code_of(objects: Iterable[object]) -> None:
    """Trust the modules of classes the user's code handed over (criteria, variants)."""
    for obj in objects:
        cls = obj if isinstance(obj, type) else type(obj)
        if not is_trusted(cls.__module__):
            trust_module(cls.__module__)
