"""Independent references of the plotting tests.

Responses are computed here with ``numpy.kron`` and
``control.initial_response`` from eq. (4) (independent of
gcons_control's closed loop and simulators). The fixtures built on them
are in ``tests/plotting/conftest.py``.
"""

import control
import numpy as np

from gcons_control import harmonic_oscillator

K_OSC = np.array([[0.41421356, 1.35219345]])   # control.care(A, B, I)[2]
DELTA_PATTERN = 2.5                            # 1 / (2 lambda_underline)
DELTA_GROUP = 0.4587                           # 1 / (2 min Re lambda(L-hat))


def closed_loop_states(net, delta, x0, t):
    """Eq. (4) solved by control.initial_response of the numpy.kron matrix."""
    A, B = harmonic_oscillator()
    L = np.asarray(net.laplacian)
    nL = 2 * net.n_agents
    Acl = np.kron(np.eye(net.n_agents), A) - delta * np.kron(L, B @ K_OSC)
    sys_ = control.ss(Acl, np.zeros((nL, 1)), np.eye(nL), np.zeros((nL, 1)))
    return np.asarray(control.initial_response(sys_, t, x0).states)


def closed_loop_response(net, delta, *, t_end=30.0, n_t=601, seed=3, state_names=True):
    """Eq. (4), x' = (I (x) A - delta L (x) BK) x, with numpy.kron and
    control.initial_response (independent of gcons_control's closedloop)."""
    A, B = harmonic_oscillator()
    L = np.asarray(net.laplacian)
    nL = 2 * net.n_agents
    Acl = np.kron(np.eye(net.n_agents), A) - delta * np.kron(L, B @ K_OSC)
    names = ([f"x_{l}[{j}]" for l in net.nodes for j in range(2)]
             if state_names else None)
    sys_ = control.ss(Acl, np.zeros((nL, 1)), np.eye(nL), np.zeros((nL, 1)),
                      states=names)
    x0 = np.random.default_rng(seed).uniform(-2.0, 2.0, nL)
    return control.initial_response(sys_, np.linspace(0.0, t_end, n_t), x0)


def assert_same_multiset(a, b, atol):
    """Equal multisets of complex numbers up to atol (optimal matching)."""
    from scipy.optimize import linear_sum_assignment

    a, b = np.asarray(a, complex).ravel(), np.asarray(b, complex).ravel()
    assert a.size == b.size
    D = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(D)
    assert D[r, c].max() <= atol, D[r, c].max()


# ---------------------------------------------------------------------------
# a stand-in for gcons_control's ConsensusResponse (simulate's return value,
# written elsewhere): exactly the interface the plots rely on
# ---------------------------------------------------------------------------

class StandInResponse(control.TimeResponseData):
    """A control.TimeResponseData with the attributes of a ConsensusResponse:
    ``net``, ``outputs_kind``, ``agents``, ``n_agent_states``, ``dt``;
    ``.plot(**kw)`` is ``plot_trajectories(self, **kw)``."""

    def __init__(self, t, rows, *, net, kind, n, agents=None, dt=0):
        full = kind == "states"
        super().__init__(t, rows, rows if full else np.zeros((0, len(t))), None,
                         issiso=False)
        self.net, self.outputs_kind, self.n_agent_states, self.dt = net, kind, n, dt
        self.agents = None if agents is None else np.asarray(agents, dtype=int)

    def plot(self, **kw):
        from gcons_control.plotting import plot_trajectories

        return plot_trajectories(self, **kw)


def reductions(X, clusters):
    """Per-cluster means and max-spreads of states X (L, n, T), by loops:
    mean[i, j] = average of x_lj over l in C_i, spread[i, j] = max over
    l in C_i of |x_lj - mean[i, j]|."""
    L, n, T = X.shape
    mean = np.zeros((len(clusters), n, T))
    spread = np.zeros((len(clusters), n, T))
    for i, c in enumerate(clusters):
        for j in range(n):
            rows = [X[l, j] for l in c]
            mean[i, j] = sum(rows) / len(rows)
            spread[i, j] = np.max([np.abs(r - mean[i, j]) for r in rows], axis=0)
    return mean, spread


def stand_in(response, net, kind, agents=None, dt=0):
    """The ConsensusResponse simulate would return for ``kind``, built from
    the states of an independent response (rows as documented: states l*n+j,
    cluster i*n+j, stats means then spreads, agents k*n+j)."""
    t = np.asarray(response.time)
    X = np.asarray(response.states).reshape(net.n_agents, -1, t.size)
    n = X.shape[1]
    mean, spread = reductions(X, net.cluster_positions)
    rows = {"states": X, "cluster_means": mean, "cluster_spread": spread,
            "cluster_stats": None if kind != "cluster_stats"
            else np.concatenate([mean, spread]),
            "agents": None if agents is None else X[list(agents)]}[kind]
    return StandInResponse(t, rows.reshape(-1, t.size), net=net, kind=kind, n=n,
                           agents=agents, dt=dt)
