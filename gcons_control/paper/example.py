"""The paper's simulation example (Section IV-B): network and agent dynamics.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under
Nonnegative Directed Graphs".
"""

import numpy as np

from .._validation import check_bool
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
    """The 10-agent network of the paper's Section IV-B (Fig. 2), reconstructed.

    Fig. 2 is not in the paper's source; this graph (weights 1 inside and 0.1
    between the clusters C1 = {1, 2}, ..., C5 = {9, 10}) is consistent with
    every published number, not the authors' drawing.

    Parameters
    ----------
    sparse : bool
        Build from a ``scipy.sparse`` matrix instead of a dense array.

    Returns
    -------
    ClusteredNetwork
        Nodes named 1-10, clusters C1-C5.

    Raises
    ------
    ParameterTypeError
        ``sparse`` is not a bool.

    Examples
    --------
    >>> from gcons_control import paper_network
    >>> paper_network().final_state_groups()        # C1, C2, C4 | C3 | C5
    ((0, 1, 3), (2,), (4,))

    See Also
    --------
    harmonic_oscillator, gcons_control.paper.reproduction.paper_comparison
    """
    sparse = check_bool(sparse, "sparse")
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
    A, B : ndarray, shapes (2, 2) and (2, 1)
        State and input matrices.

    Examples
    --------
    >>> from gcons_control import harmonic_oscillator
    >>> harmonic_oscillator()[0].tolist()
    [[0.0, 1.0], [-1.0, 0.0]]

    See Also
    --------
    paper_network
    """
    return np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([[0.0], [1.0]])
