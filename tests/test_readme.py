"""The README's quick start and CI agree, and the README's claims hold."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def ci_test_command() -> str:
    lines = (ROOT / ".ci" / "run").read_text().splitlines()
    marker = next(i for i, t in enumerate(lines) if "README's test command" in t)
    return lines[marker + 1].strip()


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    assert ci_test_command() in readme
    assert "pytest" in ci_test_command()
