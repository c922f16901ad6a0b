import pathlib

import pytest

DATA = pathlib.Path(__file__).resolve().parents[2].parent / "shared" / "data" / "robot_failures"


def parse_uci(text: str):
    """An independent reader of the UCI format: (labels, traces as lists of 15 x 6 ints)."""
    labels, traces = [], []
    lines = text.split("\n")
    i = 0
    while i < len(lines):
        if lines[i] == "":
            i += 1
            continue
        labels.append(lines[i])
        rows = [[int(v) for v in lines[i + 1 + k].split("\t")[1:]] for k in range(15)]
        assert all(lines[i + 1 + k].startswith("\t") for k in range(15))
        traces.append(rows)
        i += 16
    return labels, traces


@pytest.fixture(scope="session")
def real_lp1():
    path = DATA / "lp1.data.txt"
    if not path.exists():
        pytest.skip(f"real data not found at {path}")
    return path.read_text()


def staged(seed=0, layout=None):
    """A cell as the dataset scenes start: pal_2 in the pallet system, a part at each feeder."""
    from cell import OperationalServer
    from cell.dataset import SCENE_FEED, SCENE_PALLET
    server = OperationalServer(layout, seed=seed)
    server.stage(pallet=SCENE_PALLET, feed=SCENE_FEED, settle=0)
    return server
