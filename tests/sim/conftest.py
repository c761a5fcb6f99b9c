"""Fixtures for the simulation tests: small worlds without rendering unless a test needs it."""

import pytest

from sim.world import HandoverWorld


@pytest.fixture
def make_world():
    """make_world(scenario, seed=0, **kw) -> HandoverWorld, closed after the test."""
    made = []

    def make(scenario, seed=0, **kw):
        kw.setdefault("render", False)
        w = HandoverWorld(scenario, seed, **kw)
        made.append(w)
        return w

    yield make
    for w in made:
        w.close()
