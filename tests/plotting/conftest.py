"""Fixtures of the plotting tests: the Agg backend, every figure closed after
each test, the paper's network and an independent response of eq. (4) at
the pattern coupling.

The helpers these build on are the module ``tests/plotting/plot_helpers.py``.
"""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from gcons_control import paper_network  # noqa: E402
from tests.plotting.plot_helpers import DELTA_PATTERN, closed_loop_response  # noqa: E402


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def net():
    return paper_network()


@pytest.fixture(scope="module")
def response(net):
    return closed_loop_response(net, DELTA_PATTERN)
