import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from prctl.model import ShipModel  # noqa: E402


@pytest.fixture(scope="session")
def model():
    return ShipModel()


@pytest.fixture
def run_cli(capsys):
    """``run_cli(argv) -> (exit code, stderr)`` of the prctl CLI in this process."""
    from prctl.app.cli import main

    def run(argv):
        try:
            rc = main(list(argv))
        except SystemExit as e:  # argparse
            rc = e.code
        return rc, capsys.readouterr().err

    return run


@pytest.fixture(scope="session", autouse=True)
def _hull_cache(tmp_path_factory):
    """Computed hull coefficients go to a per-session folder, never the user's cache."""
    import os

    d = tmp_path_factory.mktemp("hull-cache")
    old = os.environ.get("PRCTL_HULL_CACHE_DIR")
    os.environ["PRCTL_HULL_CACHE_DIR"] = str(d)
    yield d
    if old is None:
        os.environ.pop("PRCTL_HULL_CACHE_DIR", None)
    else:
        os.environ["PRCTL_HULL_CACHE_DIR"] = old
