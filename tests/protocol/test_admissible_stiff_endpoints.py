"""Endpoints of an exact coupling set beside a stiff mode, at relative 1e-10.

The agent ``A = [[0, 1, 0], [0, 0, 1], [2, 0, 0]]``, ``B = e_3``, ``K = [3,
1, 1]`` has ``A - d BK`` the companion matrix of ``s^3 + d s^2 + d s + 3 d -
2``, Hurwitz exactly for ``d`` in ``(2/3, 1) U (2, inf)`` (Routh: ``3 d - 2 >
0`` and ``d^2 > 3 d - 2``).  A decoupled stable mode ``-S`` (no input, no
gain) is added: it changes no crossing, but the error margins of the
eigenvalues grow with ``||M|| ~ S``, so a crossing located only to within
its margins (the candidates of the pencil, or a bisection on the verdict)
is off by far more than 1e-10; the endpoints must come out refined to the
crossings of the Routh conditions.
"""

import numpy as np
import pytest
import scipy.linalg as sla

from gcons_control import mode_coupling_set

RTOL = 1e-10
A0 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [2.0, 0.0, 0.0]])
B0 = np.array([[0.0], [0.0], [1.0]])
K0 = np.array([[3.0, 1.0, 1.0]])


@pytest.mark.parametrize("stiff", [1e6, 1e7])
def test_endpoints_beside_a_stiff_mode(stiff):
    A = sla.block_diag(A0, [[-stiff]])
    B = np.r_[B0, [[0.0]]]
    K = np.c_[K0, [[0.0]]]
    iv = mode_coupling_set(A, B, K, 1.0).set.intervals
    assert len(iv) == 2 and iv[1][1] == np.inf
    assert iv[0][0] == pytest.approx(2.0 / 3.0, rel=RTOL)
    assert iv[0][1] == pytest.approx(1.0, rel=RTOL)
    assert iv[1][0] == pytest.approx(2.0, rel=RTOL)
