"""Shared fixtures. Trimming and linearizing the design point is done once per session."""
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
RIG_DIR = TESTS / "data" / "aircraft"


@pytest.fixture(scope="session")
def nominal_scenario():
    from acrc_jsb.studies import scenario

    return scenario.load("nominal")


@pytest.fixture(scope="session")
def design(nominal_scenario):
    from acrc_jsb.studies import runner

    return runner.design_point(nominal_scenario)


def pytest_configure(config):
    """The suite tests the signal handling of a program started the usual way, whatever started the
    suite: a test run in the background by a script (SIGINT ignored) hands Python's Ctrl-C back, so
    the processes the tests start can be interrupted. The ignored case has tests of its own."""
    import signal

    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
