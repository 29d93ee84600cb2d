"""The quotient graph (Definition 2), the reduced Laplacian L-hat (eqs. (10)-(13))
and the similarity transform of Lemma 2 (eqs. (14)-(15)).

``L-hat = L~ - R Gamma`` (a sparse matrix plus a rank-N update) in three forms:
the dense property of the network, a sparse matrix and a LinearOperator.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._memo import NetworkMemo
from .._results import Result
from .._routes import check_dense_size
from .._validation import check_network

__all__ = ["Lemma2Transform", "quotient_graph", "reduced_laplacian_parts",
           "reduced_laplacian_sparse", "reduced_laplacian_operator", "lemma2_transform"]

_memo = NetworkMemo()


@dataclass(frozen=True, repr=False)
class Lemma2Transform(Result):
    """The similarity transform of Lemma 2 and the matrices it produces.

    ``partitioned`` is L in the cluster order ``order`` of eq. (5), ``similar =
    S_inv @ partitioned @ S`` eq. (14) (``S = blkdg{[[1, 0], [1, I]]}``) and
    ``block_triangular = similar[perm][:, perm] = [[L_G, Gamma], [0, L_hat]]``
    eq. (15), also ``T_inv @ L @ T`` in the user's node order (the columns of
    ``T``: the cluster indicators, then the non-representatives' unit vectors).
    """

    order: np.ndarray
    perm: np.ndarray
    S: object
    S_inv: object
    partitioned: object
    similar: object
    block_triangular: object
    T: object
    T_inv: object
    quotient_block: object
    coupling_block: object
    reduced_block: object
    lower_left_block: object

    _repr_fields = ("order",)

    def __str__(self):
        def shape(M):
            return "x".join(map(str, np.shape(M)))

        low = self.lower_left_block
        low = abs(low).max() if np.size(low) else 0.0
        return (f"Lemma 2 transform (eqs. (14)-(15)) of a {shape(self.partitioned)} Laplacian: "
                f"T_inv L T = [[L_G ({shape(self.quotient_block)}), Gamma "
                f"({shape(self.coupling_block)})], [0, L-hat ({shape(self.reduced_block)})]]; "
                f"largest |entry| of the lower-left block {float(low):.3g}")

    def _to_dict(self, d):
        # the matrices are large: their shapes (the arrays are the attributes)
        return {k: list(np.shape(v)) for k, v in d.items()}


def quotient_graph(net):
    """The quotient graph of Definition 2 as a :class:`networkx.DiGraph`.

    Node ``i`` is cluster i (attributes ``members``, the node names, ``size``
    and ``label``, the cluster name); the edge ``j -> i`` has ``weight =
    alpha_ij`` (eq. (6)), an average per receiving node (networkx's
    ``quotient_graph`` sums instead).

    Parameters
    ----------
    net : ClusteredNetwork

    Returns
    -------
    networkx.DiGraph

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    >>> Q = quotient_graph(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in"))
    >>> list(Q.edges(data="weight"))
    [(0, 1, 0.5)]
    """
    check_network(net, equitable=False)
    import networkx as nx

    Q = nx.DiGraph()
    names = net.cluster_names
    for i, members in enumerate(net.clusters):
        Q.add_node(i, members=members, size=len(members), label=names[i])
    coo = net.csr.quotient_adjacency.tocoo()
    Q.add_weighted_edges_from(zip(coo.col.tolist(), coo.row.tolist(), coo.data.tolist()))
    return Q


def _parts(net):
    L = net.csr.laplacian
    nr, reps = net.nonrepresentatives, net.representatives
    m = nr.size
    A = sp.csr_array(L[nr][:, nr])
    Bm = sp.csr_array(L[reps][:, nr])
    R = sp.csr_array((np.ones(m), (np.arange(m), net.labels[nr])), shape=(m, net.n_clusters))
    return A, Bm, R


def reduced_laplacian_parts(net):
    r"""``(L~, Gamma, R)`` with ``L-hat = L~ - R @ Gamma`` (all ``csr_array``).

    ``L~ = L[nr][:, nr]`` (eq. (12)), ``Gamma = L[reps][:, nr]`` (eq. (11)),
    ``R[r, i] = 1`` iff row r of L-hat is in cluster i (``nr``, ``reps``: the
    network's non-representatives and representatives); kept per network.

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    >>> Lt, G, R = reduced_laplacian_parts(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in"))
    >>> (Lt - R @ G).toarray()
    array([[ 2. ,  0. ],
           [-0.5,  2.5]])
    """
    return _memo.get(net, "parts", lambda: _parts(net))


def reduced_laplacian_sparse(net):
    r"""L-hat of eqs. (10)-(13) as a sparse ``csr_array`` (row l of L minus the
    representative's row, on the non-representative columns).

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    >>> reduced_laplacian_sparse(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")).toarray()
    array([[ 2. ,  0. ],
           [-0.5,  2.5]])
    """
    A, Bm, R = reduced_laplacian_parts(net)
    out = sp.csr_array(A - R @ Bm)
    out.eliminate_zeros()
    return out


def reduced_laplacian_operator(net):
    """L-hat as a :class:`scipy.sparse.linalg.LinearOperator`, ``L~ v - R (Gamma v)``
    without forming L-hat (memory O(E)).

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    >>> reduced_laplacian_operator(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")) @ np.ones(2)
    array([2., 2.])
    """
    return parts_operator(*reduced_laplacian_parts(net))


def parts_operator(A, Bm, R):
    """The LinearOperator ``A - R @ Bm`` of sparse ``A`` (m, m), ``Bm`` (N, m),
    ``R`` (m, N)."""
    RT, BmT, AT = sp.csr_array(R.T), sp.csr_array(Bm.T), sp.csr_array(A.T)
    m = A.shape[0]
    return spla.LinearOperator(
        (m, m), dtype=np.float64,
        matvec=lambda v: A @ v - R @ (Bm @ v),
        rmatvec=lambda v: AT @ v - BmT @ (RT @ v),
        matmat=lambda V: A @ V - R @ (Bm @ V))


def lemma2_transform(net, *, dense_limit=None):
    """The transform of Lemma 2: eqs. (14)-(15) and the matrix ``T``.

    Parameters
    ----------
    net : ClusteredNetwork
    dense_limit : int, optional
        Size guard of a dense network (whose matrices are dense).

    Returns
    -------
    Lemma2Transform
        ``T_inv @ L @ T == [[L_G, Gamma], [0, L_hat]]`` under Assumption 1.

    Raises
    ------
    DenseTooLargeError
        A dense network above ``dense_limit``.

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    >>> lemma2_transform(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")).block_triangular
    array([[ 0. ,  0. , -1. ,  0. ],
           [-0.5,  0.5,  0. , -1. ],
           [ 0. ,  0. ,  2. ,  0. ],
           [ 0. ,  0. , -0.5,  2.5]])
    """
    check_network(net, equitable=False)
    if not net.is_sparse:
        check_dense_size(net.n_agents, what="lemma2_transform()",
                         alternative="a sparse network", dense_limit=dense_limit)
    n, N = net.n_agents, net.n_clusters
    order, off, lab = net.cluster_order, net.cluster_offsets, net.labels
    P = sp.csr_array((np.ones(n), (np.arange(n), order)), shape=(n, n))
    partitioned = sp.csr_array(P @ net.csr.laplacian @ P.T)
    rest = np.ones(n, dtype=bool)
    rest[off[:-1]] = False                        # positions after each block's first
    rest = np.flatnonzero(rest)
    E = sp.csr_array((np.ones(rest.size), (rest, off[:-1][lab[order]][rest])), shape=(n, n))
    eye = sp.eye_array(n, format="csr")
    S, S_inv = sp.csr_array(eye + E), sp.csr_array(eye - E)
    similar = sp.csr_array(S_inv @ partitioned @ S)
    perm = np.r_[off[:-1], rest].astype(np.intp)
    bt = sp.csr_array(similar[perm][:, perm])
    nr, reps = net.nonrepresentatives, net.representatives

    def picks(idx):                               # the rows e_k^T, k in idx
        return sp.csr_array((np.ones(idx.size), (np.arange(idx.size), idx)), shape=(idx.size, n))

    T = sp.hstack([net.csr.indicator, picks(nr).T], format="csr")
    T_inv = sp.vstack([picks(reps), picks(nr) - picks(reps[lab[nr]])], format="csr")

    def out(M):
        M = sp.csr_array(M)
        return M if net.is_sparse else M.toarray()

    return Lemma2Transform(
        order=np.array(order), perm=perm, S=out(S), S_inv=out(S_inv),
        partitioned=out(partitioned), similar=out(similar), block_triangular=out(bt),
        T=out(T), T_inv=out(T_inv), quotient_block=out(bt[:N][:, :N]),
        coupling_block=out(bt[:N][:, N:]), reduced_block=out(bt[N:][:, N:]),
        lower_left_block=out(bt[N:][:, :N]))
