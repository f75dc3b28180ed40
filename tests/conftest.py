import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from prctl.model import ShipModel  # noqa: E402


@pytest.fixture(scope="session")
def model():
    return ShipModel()
