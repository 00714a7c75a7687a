"""The examples in the labdata docstrings run and give what they show."""

import doctest

import pytest

from condperc.labdata import _fit, _read


@pytest.mark.parametrize("module", [_read, _fit], ids=lambda m: m.__name__)
def test_docstring_examples(module):
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0
    assert result.failed == 0
