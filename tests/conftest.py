"""Shared test configuration for pfcs.

* ``SHARED``: the project's shared data directory (``<checkout>/../shared``), or the
  directory named by ``PFCS_SHARED_DIR``.
* ``shared_dir`` fixture / ``@pytest.mark.requires_shared`` marker: skip with a clear
  reason when the shared data is absent -- or fail, when ``PFCS_REQUIRE_SHARED=1``.
* ``tests/`` is put on ``sys.path`` so test modules can ``import reference``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

TESTS_DIR = Path(__file__).resolve().parent
if str(TESTS_DIR) not in sys.path:
    sys.path.insert(0, str(TESTS_DIR))

SHARED = Path(os.environ.get("PFCS_SHARED_DIR") or TESTS_DIR.parents[1] / "shared")


def shared_available() -> bool:
    return (SHARED / "data").is_dir()


def _missing_shared():
    msg = (
        f"shared data not found at {SHARED} (set PFCS_SHARED_DIR to its location; "
        "PFCS_REQUIRE_SHARED=1 turns this skip into a failure)"
    )
    if os.environ.get("PFCS_REQUIRE_SHARED") == "1":
        pytest.fail(msg, pytrace=False)
    pytest.skip(msg)


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "requires_shared: needs the shared data directory (see conftest.SHARED)"
    )


def pytest_runtest_setup(item):
    if item.get_closest_marker("requires_shared") and not shared_available():
        _missing_shared()


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The shared data directory; skips (or fails, see module doc) when it is absent."""
    if not shared_available():
        _missing_shared()
    return SHARED
