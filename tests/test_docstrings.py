"""The examples in the docstrings run (on the installed package)."""

import doctest
import importlib
import pkgutil

import pytest

import mountopt


def modules():
    for info in pkgutil.walk_packages(mountopt.__path__, "mountopt."):
        yield info.name


@pytest.mark.parametrize("name", sorted(modules()))
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
