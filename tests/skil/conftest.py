from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "robot_failures"


@pytest.fixture(scope="session")
def data_dir() -> Path:
    if not DATA.is_dir():
        pytest.skip(f"real data not found at {DATA}")
    return DATA


@pytest.fixture(scope="session")
def lp1(data_dir):
    from skil.data import read_problem
    return read_problem(data_dir / "lp1.data.txt")


@pytest.fixture(scope="session")
def lp4(data_dir):
    from skil.data import read_problem
    return read_problem(data_dir / "lp4.data.txt")
