from pathlib import Path

import pytest

from evopt import load_problem

ROOT = Path(__file__).resolve().parents[1]
ZOE = ROOT / "problems" / "renault_zoe.toml"
TESLA = ROOT / "problems" / "tesla_model3.toml"


@pytest.fixture(scope="session")
def zoe():
    return load_problem(ZOE)


@pytest.fixture(scope="session")
def tesla():
    return load_problem(TESLA)
