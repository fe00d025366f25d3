"""Shared fixtures. The tests import the installed package (pytest --import-mode=importlib)."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

import mountopt

V6_TEXT = (mountopt.shipped_problems()["v6_diesel"]).read_text(encoding="utf-8")


@pytest.fixture(scope="session")
def v6():
    return mountopt.load_problem("v6_diesel")


@pytest.fixture(scope="session")
def table():
    return mountopt.load_problem("symmetric_table")


@pytest.fixture
def v6_text() -> str:
    return V6_TEXT


class CliResult:
    def __init__(self, code: int, out: str, err: str) -> None:
        self.code, self.out, self.err = code, out, err


@pytest.fixture
def cli():
    """Run ``mountopt.cli.main`` in-process, capturing stdout and stderr."""

    def run(*argv: str) -> CliResult:
        from mountopt.cli import main

        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main([str(a) for a in argv])
        return CliResult(code, out.getvalue(), err.getvalue())

    return run


@pytest.fixture
def cli_subprocess(tmp_path):
    """Run ``python -m mountopt`` in a fresh interpreter, from a folder outside the checkout."""

    def run(*argv: str, cwd: Path | None = None, timeout: float = 600) -> CliResult:
        env = dict(os.environ, PYTHONWARNINGS="ignore")
        proc = subprocess.run(
            [sys.executable, "-m", "mountopt", *map(str, argv)],
            capture_output=True,
            text=True,
            cwd=cwd or tmp_path,
            env=env,
            timeout=timeout,
            check=False,
        )
        return CliResult(proc.returncode, proc.stdout, proc.stderr)

    return run


@pytest.fixture(autouse=True, scope="session")
def _private_compile_cache(tmp_path_factory):
    """Tests never read or fill the user's compiled-NLP cache (~/.cache/mountopt)."""
    os.environ["MOUNTOPT_CACHE"] = str(tmp_path_factory.mktemp("compile-cache"))
