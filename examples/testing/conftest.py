"""Fixtures for testing the example machine `explore_until_found` with pytest, the way RAFCON users test their
machines in CI: load it once per test (a fresh object model), run it through `rafcon_rs`, read the result."""

import os

import pytest

import rafcon_rs

EXAMPLES = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def machine():
    """The example machine `explore_until_found`, freshly loaded."""
    return rafcon_rs.load(os.path.join(EXAMPLES, "explore_until_found"))


@pytest.fixture(autouse=True)
def fresh_global_variables():
    """Each test starts without the global variables an earlier run set."""
    gvm = rafcon_rs.global_variables()
    for key in list(gvm.get_all_keys()):
        gvm.delete_variable(key)
    yield
