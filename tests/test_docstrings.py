"""The docstring examples of modules that tests/test_logic.py does not run."""

from __future__ import annotations

import doctest
import importlib

import pytest


@pytest.mark.parametrize(
    "name", ["parcc.limits", "parcc.io.palette", "parcc.io.render", "parcc.io.notebook", "parcc.plan.grid",
             "parcc.io.contact", "parcc.infer.model", "parcc.infer.alternatives"]
)
def test_docstring_examples(name: str) -> None:
    mod = importlib.import_module(name)
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
