"""The docstrings' examples run and give what they show."""

import doctest

import dtfel
import dtfel.dask


def test_docstring_examples():
    for m in (dtfel, dtfel.dask):
        r = doctest.testmod(m, optionflags=doctest.ELLIPSIS)
        assert r.failed == 0, m.__name__
    assert doctest.testmod(dtfel).attempted >= 8
