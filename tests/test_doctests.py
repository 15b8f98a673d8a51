"""Every public docstring example runs (against the installed package); examples may use
``sp`` for ``import stiffpose as sp``, the convention of the README and the docs."""

import doctest
import importlib
import pkgutil

import pytest

import stiffpose

MODULES = sorted(m.name for m in pkgutil.walk_packages(stiffpose.__path__, "stiffpose.")
                 if not m.name.endswith("__main__"))


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, extraglobs={"sp": stiffpose}, optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    assert res.failed == 0
