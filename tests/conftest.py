"""Shared fixtures."""

import pytest

from tests.cli_small import SMALL


@pytest.fixture
def case_file(tmp_path):
    """The small case (``tests.cli_small.SMALL``) written to a file."""
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    return p


def has_module(name: str) -> bool:
    """Whether ``name`` imports here (an optional solver backend)."""
    import importlib

    try:
        importlib.import_module(name)
    except ImportError:
        return False
    return True


#: CHOLMOD (scikit-sparse) is installed: its factor path is tested too
HAS_CHOLMOD = has_module("sksparse.cholmod")
#: cholespy is installed (``ttbs[fast]``)
HAS_CHOLESPY = has_module("cholespy")


@pytest.fixture
def superlu_only(monkeypatch):
    """SuperLU as the one sparse backend, as on a machine with neither scikit-sparse nor
    cholespy: for the tests of that path and of the band-or-sparse choice, which would take
    CHOLMOD or cholespy where one is installed (``ttbs.fem.factor.available_backends``)."""
    import ttbs.fem.factor

    monkeypatch.setattr(ttbs.fem.factor, "available_backends", lambda: ["superlu"])
