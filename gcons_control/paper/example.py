"""The paper's simulation example (Section IV-B): network and agent dynamics.

:func:`paper_network` (the 10-agent network of Fig. 2, reconstructed from
the published numbers), :func:`harmonic_oscillator` (the agents of eq.
(33)) and the edge lists they are built from.  The published numbers and
their comparison are in :mod:`gcons_control.paper.reproduction`.

This module imports numpy only (plus the graph layer and the exceptions).

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under
Nonnegative Directed Graphs", Section IV-B.
"""

import numpy as np

from ..exceptions import ParameterTypeError
from ..graph.network import ClusteredNetwork

__all__ = [
    "paper_network",
    "harmonic_oscillator",
    "PAPER_CLUSTERS",
    "PAPER_INTRA_EDGES",
    "PAPER_INTER_EDGES",
]

#: The clusters of Section IV-B in the paper's 1-based numbering.
PAPER_CLUSTERS = ((1, 2), (3, 4), (5, 6), (7, 8), (9, 10))

#: Intra-cluster edges ``(k, l)`` meaning k -> l, weight 1 (1-based).
PAPER_INTRA_EDGES = ((1, 2), (3, 4), (5, 6), (6, 5), (7, 8), (8, 7), (9, 10))

#: Inter-cluster edges ``(k, l)`` meaning k -> l, weight 0.1 (1-based).
PAPER_INTER_EDGES = ((7, 1), (8, 2), (1, 7), (2, 8), (7, 3), (7, 4), (8, 3),
                     (8, 4), (5, 9), (6, 10), (3, 9), (4, 10))


def paper_network(*, sparse=False):
    """The 10-agent network of the paper's Section IV-B (Fig. 2).

    **A reconstruction.** The paper's Fig. 2 is not in its source; this
    graph is one consistent with every number the paper publishes: clusters
    C1 = {1, 2}, ..., C5 = {9, 10}; intra-cluster weights 1 and
    inter-cluster weights 0.1; Assumption 1 holds; cluster spanning trees
    exist; ``min Re lambda(L-hat) = 1.0901`` (printed as 1.09) and
    ``lambda_underline = 0.2``; at ``delta = 2.5`` clusters C1, C2 and C4
    merge while C3 and C5 stay distinct, with C5 between C1 and C3. It is
    not the authors' drawing.

    Nodes are named 1-10 as in the paper (``net.nodes``; positions, the
    rows of every matrix, are ``0..9``), clusters C1-C5
    (``net.cluster_names``):

    * weight 1: 1->2, 3->4, 5->6, 6->5, 7->8, 8->7, 9->10
    * weight 0.1: 7->1, 8->2, 1->7, 2->8, 7->3, 7->4, 8->3, 8->4, 5->9,
      6->10, 3->9, 4->10

    Parameters
    ----------
    sparse : bool
        Build from a ``scipy.sparse`` matrix instead of a dense array.

    Returns
    -------
    ClusteredNetwork

    Raises
    ------
    ParameterTypeError
        ``sparse`` is not a bool.

    See Also
    --------
    harmonic_oscillator, gcons_control.paper.reproduction.paper_comparison

    Notes
    -----
    In the paper: Section IV-B, Fig. 2.

    Examples
    --------
    >>> from gcons_control.graph.spectral import min_re_reduced_eigenvalue, lambda_underline
    >>> net = paper_network()
    >>> net.is_equitable(), net.has_cluster_spanning_trees()
    (True, True)
    >>> round(float(min_re_reduced_eigenvalue(net)), 4), round(float(lambda_underline(net)), 4)
    (1.0901, 0.2)
    >>> net.nodes[:3], net.cluster_names[:2]
    ((1, 2, 3), ('C1', 'C2'))
    >>> net.final_state_groups()                # clusters by index: C1, C2, C4 | C3 | C5
    ((0, 1, 3), (2,), (4,))
    """
    if not isinstance(sparse, (bool, np.bool_)):
        raise ParameterTypeError(f"sparse must be True or False, got {sparse!r}")
    W = np.zeros((10, 10))
    for (k, l) in PAPER_INTRA_EDGES:
        W[l - 1, k - 1] = 1.0
    for (k, l) in PAPER_INTER_EDGES:
        W[l - 1, k - 1] = 0.1
    if sparse:
        import scipy.sparse as sp

        W = sp.csr_array(W)
    # the paper's names: nodes 1..10 (signals x_1[j]), clusters C1..C5 (mean_C1[j])
    named = {f"C{i + 1}": list(c) for i, c in enumerate(PAPER_CLUSTERS)}
    return ClusteredNetwork(W, named, nodes=range(1, 11), convention="in")


def harmonic_oscillator():
    """The agents of eq. (33): ``A = [[0, 1], [-1, 0]]``, ``B = [[0], [1]]``.

    Returns
    -------
    A : (2, 2) ndarray
    B : (2, 1) ndarray

    See Also
    --------
    paper_network

    Notes
    -----
    In the paper: eq. (33).

    Examples
    --------
    >>> A, B = harmonic_oscillator()
    >>> A.tolist(), B.tolist()
    ([[0.0, 1.0], [-1.0, 0.0]], [[0.0], [1.0]])
    """
    return np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([[0.0], [1.0]])
