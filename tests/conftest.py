"""Fixtures shared by every test directory: the hand-made reference cases
(``ref_case``) and the small two-cluster network (``small_W``); the
hypothesis profile of the whole suite.

The references themselves are the module ``tests/references.py``; the
plotting tests' fixtures are in ``tests/plotting/conftest.py``.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

from tests.references import REF_CASES

# A test fails only for a wrong answer: no per-example deadline and no
# health check on how long data generation takes (both are wall-clock
# limits that a loaded machine trips). Settings objects made in the test
# modules start from this profile.
settings.register_profile("gcons", deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("gcons")


@pytest.fixture(params=REF_CASES, ids=[c.name for c in REF_CASES])
def ref_case(request):
    return request.param


@pytest.fixture
def small_W():
    """The 4-node two-cluster example of the ClusteredNetwork docstring."""
    return np.array([[0, 1, 0, 0],
                     [1, 0, 0, 0],
                     [.5, 0, 0, 1],
                     [0, .5, 1, 0]], dtype=float)

