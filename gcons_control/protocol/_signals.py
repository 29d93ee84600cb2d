"""Signals of the closed loop (private): labels, input and output maps.

:class:`Signals` is the one builder of signal labels (``x_<node>[j]``);
:class:`InputMap` and :class:`OutputMap` are the closed loop's inputs and
outputs, :func:`closed_loop_ss` its ``control.StateSpace`` (eq. (4)).
"""

import re

import numpy as np
import scipy.sparse as sp

import control

from .._memo import NetworkMemo
from ..exceptions import DimensionError, ParameterError
from ._spectra import dense

__all__ = []

_IDENTIFIER = re.compile(r"\w+")
_labels_memo = NetworkMemo()


def label_keys(names):
    """The key of each name in a label: ``str(name)`` if all are distinct identifiers, else ``p<position>``."""
    keys = [str(v) for v in names]
    if len(set(keys)) == len(keys) and all(_IDENTIFIER.fullmatch(k) for k in keys):
        return keys
    prefix, taken = "p", set(keys)
    while any(f"{prefix}{i}" in taken for i in range(len(keys))):
        prefix += "p"
    return [f"{prefix}{i}" for i in range(len(keys))]


class Signals:
    """The signal labels of one network (the package's one label builder).

    Every signal of one agent (cluster) shares one base ``<prefix>_<key>``
    indexed ``[0..n-1]``: ``x`` states, ``e`` errors of eq. (9), ``u`` inputs
    through B, ``w`` state inputs, ``mean`` / ``spread`` cluster statistics.
    """

    def __init__(self, net):
        self.node_keys = _labels_memo.get(net, "nodes", lambda: label_keys(net.nodes))
        self.cluster_keys = _labels_memo.get(net, "clusters",
                                             lambda: label_keys(net.cluster_names))

    @staticmethod
    def _labels(prefix, keys, items, n):
        return [f"{prefix}_{keys[i]}[{j}]" for i in items for j in range(n)]

    def agents(self, prefix, positions, n):
        """``prefix_<node>[j]`` for the agents at ``positions``, ``j < n``."""
        return self._labels(prefix, self.node_keys, positions, n)

    def clusters(self, prefix, clusters, n):
        """``prefix_<cluster>[j]`` for the clusters (indices) listed, ``j < n``."""
        return self._labels(prefix, self.cluster_keys, clusters, n)


_AGENT_STATE = re.compile(r"(?:(?P<sys>.*)_)?x_(?P<key>.+)\[(?P<j>\d+)\]\Z")


def agent_state_rows(labels, net, what="response"):
    """Rows ``(L, n)`` of the agents' states ``x_<node>[j]`` (also ``<subsystem>_x_<node>[j]``).

    Raises DimensionError when the labels do not say which signals they are;
    the number of signals is never used to guess.
    """
    keys = {k: i for i, k in enumerate(Signals(net).node_keys)}
    L = net.n_agents
    found = {}                  # subsystem prefix -> {(position, j): row}
    for row, label in enumerate(map(str, labels)):
        m = _AGENT_STATE.match(label)
        if m is None:
            continue
        # the key may itself hold "_x_": try every split, keep those naming a node
        for sys_, key in _splits(label, m):
            if key in keys:
                found.setdefault(sys_, {})[(keys[key], int(m["j"]))] = row
                break
    hint = ("label the agents' states x_<node>[j] (closed_loop and simulate do), "
            "or pass the agents' final states as an (L, n) array")
    if not found:
        shown = ", ".join(map(str, list(labels)[:4]))
        raise DimensionError(
            f"{what}: no signal is labelled x_<node>[j] for a node of net (signals "
            f"{shown}{', ...' if len(labels) > 4 else ''}), so which of the "
            f"{len(labels)} are the {L} agents' states is not known; {hint}")
    if len(found) > 1:
        raise DimensionError(
            f"{what}: the subsystems {sorted(p or '(top level)' for p in found)} all "
            f"have states x_<node>[j]; pass the agents' subsystem's states alone")
    (prefix, rows), = found.items()
    n = 1 + max(j for _, j in rows)
    missing = [(v, j) for v in range(L) for j in range(n) if (v, j) not in rows]
    if missing:
        v, j = missing[0]
        raise DimensionError(
            f"{what}: the agents' states x_<node>[j] are incomplete: {len(missing)} of "
            f"{L} x {n} missing, e.g. x_{Signals(net).node_keys[v]}[{j}]"
            + (f" (subsystem {prefix!r})" if prefix else "") + f"; {hint}")
    return np.array([[rows[(v, j)] for j in range(n)] for v in range(L)], dtype=np.intp)


def _splits(label, m):
    """``(subsystem, key)`` readings of an ``..._x_<key>[j]`` label, outermost first."""
    body = label[:label.rindex("[")]
    if body.startswith("x_"):
        yield None, body[2:]
    start = 0
    while True:
        i = body.find("_x_", start)
        if i < 0:
            return
        yield body[:i], body[i + 3:]
        start = i + 1


def agent_positions(net, agents, name):
    """Validated positions of agents given by node name (an integer is a name, never a position)."""
    if isinstance(agents, (str, bytes)) or not hasattr(agents, "__iter__"):
        raise ParameterError(f"{name} as agents must be a non-empty sequence of node "
                             f"names, got {agents!r}")
    items = list(np.asarray(agents).tolist() if isinstance(agents, np.ndarray) else agents)
    if not items:
        raise ParameterError(f"{name} names no agent (an empty sequence)")
    index = _labels_memo.get(net, "node_index",
                             lambda: {v: i for i, v in enumerate(net.nodes)})
    pos = []
    for a in items:
        if isinstance(a, (bool, np.bool_)):
            raise ParameterError(f"{name} must list agents, got a boolean {a!r}")
        try:
            pos.append(index[a])
        except (KeyError, TypeError):
            shown = ", ".join(map(repr, net.nodes[:3])) + (", ..." if net.n_agents > 3
                                                           else "")
            raise ParameterError(f"{name} names {a!r}, which is not a node of net (the "
                                 f"agents are named by net.nodes: {shown})") from None
    pos = np.asarray(pos, dtype=np.intp)
    if np.unique(pos).size != pos.size:
        raise ParameterError(f"{name} lists an agent twice: {items!r}")
    return pos


#: The named input kinds of the closed loop (besides chosen agents and None).
INPUT_KINDS = ("states", "agents", "clusters")

#: The named output kinds of the closed loop (besides chosen agents).
OUTPUT_KINDS = ("states", "cluster_means", "cluster_errors")


#: Output statistics of :func:`gcons_control.simulate` that are not linear in
#: the states, so no ``C`` of a `control.StateSpace` gives them.
NONLINEAR_OUTPUTS = ("cluster_spread", "cluster_stats")


def _kind(value, name, kinds, net, *, none=""):
    if isinstance(value, str) and value in NONLINEAR_OUTPUTS and kinds is OUTPUT_KINDS:
        raise ParameterError(
            f"{name}={value!r} is a spread (max or rms over a cluster), not a linear "
            "output y = C x of the closed loop; simulate(..., outputs="
            f"{value!r}) computes it, closed_loop offers {OUTPUT_KINDS} or agents")
    if isinstance(value, str):
        if value not in kinds:
            raise ParameterError(f"{name} must be one of {kinds}, a sequence of agents "
                                 f"(node names, net.nodes){none}, got {value!r}")
        return value, None
    return "chosen", agent_positions(net, value, name)


class InputMap:
    """Exogenous inputs of the closed loop (4): kind, labels and ``B_cl``."""

    def __init__(self, net, B, n, inputs, name="inputs"):
        self.net, self.B, self.n = net, B, n
        if inputs is None:
            self.kind, self.positions, self.m, self.labels = None, None, 0, []
            return
        self.kind, self.positions = _kind(inputs, name, INPUT_KINDS, net, none=" or None")
        sig, n_u = Signals(net), B.shape[1]
        if self.kind == "states":
            self.labels = sig.agents("w", range(net.n_agents), n)
        elif self.kind == "agents":
            self.labels = sig.agents("u", range(net.n_agents), n_u)
        elif self.kind == "clusters":
            self.labels = sig.clusters("u", range(net.n_clusters), n_u)
        else:
            self.labels = sig.agents("u", self.positions.tolist(), n_u)
        self.m = len(self.labels)

    def selector(self):
        """The agent-level matrix E with ``B_cl = E (x) B`` (not for "states")."""
        L = self.net.n_agents
        if self.kind == "agents":
            return sp.eye_array(L, format="csr")
        if self.kind == "clusters":
            return sp.csr_array((np.ones(L), (np.arange(L), np.asarray(self.net.labels))),
                                shape=(L, self.net.n_clusters))
        k = self.positions.size
        return sp.csr_array((np.ones(k), (self.positions, np.arange(k))), shape=(L, k))

    def matrix(self):
        """Dense ``B_cl``, shape ``(n L, m)``."""
        L, n = self.net.n_agents, self.n
        if self.kind is None:
            return np.zeros((n * L, 0))
        if self.kind == "states":
            return np.eye(n * L)
        return np.kron(self.selector().toarray(), self.B)

    def forcing(self, U):
        """``B_cl u`` on the agent layout: ``(L, n, k)`` for ``U`` ``(m, k)``."""
        L, n, k = self.net.n_agents, self.n, U.shape[1]
        if self.kind == "states":
            return U.reshape(L, n, k)
        n_u = self.B.shape[1]
        Uc = U.reshape(-1, n_u, k)                                  # (groups, n_u, k)
        per = np.einsum("jk,gkt->gjt", self.B, Uc)                  # (groups, n, k)
        if self.kind == "agents":
            return per
        if self.kind == "clusters":
            return per[np.asarray(self.net.labels)]
        F = np.zeros((L, n, k))
        F[self.positions] = per
        return F


class OutputMap:
    """Outputs of the closed loop (4): kind, labels and ``C`` (``kinds`` also the spreads)."""

    def __init__(self, net, n, outputs, name="outputs", kinds=OUTPUT_KINDS):
        self.net, self.n = net, n
        self.kind, self.positions = _kind(outputs, name, kinds, net)
        sig, L, N = Signals(net), net.n_agents, net.n_clusters
        self.nonrep = np.asarray(net.nonrepresentatives, dtype=np.intp)
        self.rep = np.asarray(net.representatives, dtype=np.intp)[
            np.asarray(net.labels)[self.nonrep]]
        if self.kind == "states":
            self.labels = sig.agents("x", range(L), n)
        elif self.kind == "chosen":
            self.labels = sig.agents("x", self.positions.tolist(), n)
        elif self.kind == "cluster_errors":
            if L == N:
                raise ParameterError(
                    f"{name}='cluster_errors': every cluster of net is a singleton "
                    "(L = N), so there is no intra-cluster error (eq. (9))")
            self.labels = sig.agents("e", self.nonrep.tolist(), n)
        else:
            mean, spread = sig.clusters("mean", range(N), n), sig.clusters("spread", range(N), n)
            self.labels = {"cluster_means": mean, "cluster_spread": spread,
                           "cluster_stats": mean + spread}[self.kind]

    def matrix(self):
        """Dense ``C``, shape ``(p, n L)``."""
        net, n, L = self.net, self.n, self.net.n_agents
        if self.kind == "states":
            return np.eye(n * L)
        if self.kind == "chosen":
            E = np.zeros((self.positions.size, L))
            E[np.arange(self.positions.size), self.positions] = 1.0
        elif self.kind == "cluster_means":
            E = np.zeros((net.n_clusters, L))
            lab = np.asarray(net.labels)
            E[lab, np.arange(L)] = 1.0 / np.asarray(net.cluster_sizes, float)[lab]
        else:
            nonrep, rep = self.nonrep, self.rep
            E = np.zeros((nonrep.size, L))
            E[np.arange(nonrep.size), nonrep] = 1.0
            E[np.arange(nonrep.size), rep] = -1.0
        return np.kron(E, np.eye(n))


def state_space(A, Bm, C, *, states, inputs, outputs, name=None, dt=0):
    """``control.StateSpace(A, Bm, C, 0, dt)`` with labels (a placeholder input when there is none)."""
    k, p, m = A.shape[0], C.shape[0], Bm.shape[1]
    kw = {} if name is None else {"name": name}
    if m:
        return control.StateSpace(A, Bm, C, np.zeros((p, m)), dt, states=states,
                                  outputs=outputs, inputs=inputs, **kw)
    sys = control.StateSpace(A, np.zeros((k, 1)), C, np.zeros((p, 1)), dt,
                             states=states, outputs=outputs, inputs=["_"], **kw)
    sys.B = np.zeros((k, 0))
    sys.D = np.zeros((p, 0))
    sys.ninputs = 0
    sys.input_index = {}
    return sys


def autonomous_ss(A, states, name, dt=0):
    """``StateSpace(A, [], I, [])``: outputs = states, no inputs."""
    k = A.shape[0]
    return state_space(A, np.zeros((k, 0)), np.eye(k), states=states, inputs=[],
                       outputs=states, name=name, dt=dt)


def state_matrix(A, BK, M, delta):
    """``I (x) A - delta M (x) BK`` for a dense square ``M``."""
    return np.kron(np.eye(M.shape[0]), A) - delta * np.kron(M, BK)


def closed_loop_ss(A, B, K, net, delta, *, inputs=None, outputs=None, name=None, dt=0):
    """The `control.StateSpace` of eq. (4) on checked arguments."""
    n = A.shape[0]
    A_cl = state_matrix(A, B @ K, dense(net.laplacian).astype(float, copy=False), delta)
    states = Signals(net).agents("x", range(net.n_agents), n)
    inputs = InputMap(net, B, n, None) if inputs is None else inputs
    outputs = OutputMap(net, n, "states") if outputs is None else outputs
    return state_space(A_cl, inputs.matrix(), outputs.matrix(), states=states,
                       inputs=inputs.labels, outputs=outputs.labels, name=name, dt=dt)
