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
