"""Shared fixtures (helpers: tests/helpers/), the property tests' profile, the configs' resolvers,
and the ``slow`` marker on every test under tests/integration/."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import settings

from pedstate.cli import register_resolvers
from pedstate.tracks.track import Track
from tests.helpers.tracks import SHARED, make_track

# Property tests draw the same examples on every run: a verdict never depends on the day's seed.
settings.register_profile("pedstate", derandomize=True, deadline=None)
settings.load_profile("pedstate")
# The configs' resolvers, for the tests that compose them in this process (as every command does).
register_resolvers()


@pytest.fixture
def walking_track() -> Track:
    return make_track(walking=True)


@pytest.fixture
def shared_jaad() -> Path:
    path = SHARED / "JAAD"
    if not (path / "annotations").is_dir():
        pytest.skip("../shared/JAAD is not present")
    return path


def pytest_collection_modifyitems(config, items):
    """Everything under tests/integration/ runs the commands in subprocesses: ``slow``."""
    for item in items:
        if "integration" in Path(str(item.fspath)).parts:
            item.add_marker(pytest.mark.slow)
