"""Section III: reaches, the Frobenius form (19)-(20) and Theorem 3's final states (24).

With cluster spanning trees (Theorem 2) the MAS (4) converges, for delta
large enough, to ``x(t) -> (Pi (x) e^{At}) x(0)`` with ``Pi = U V^T``
(Theorem 3, eq. (24)): column p of ``V`` is the left zero-eigenvector
``nu_p`` of the p-th block of the Frobenius form, column p of ``U`` is
``mu_p``, 1 on that block and given by eq. (24b) on the common part F.
``U`` is constant on clusters: under Assumption 1, ``L H = H L_G`` for the
cluster indicator H, so ``U = H U-bar`` with ``U-bar`` (N, m) the
final-state weights of the clusters, from one N x N solve.

This module imports numpy and scipy only.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .._progress import honours_progress
from .._components import first_node_of
from .._grouping import group_close
from .._memo import NetworkMemo
from .._results import Result
from .._routes import check_dense_size
from .._tolerances import ROW_RTOL
from .._validation import check_progress, check_tol
from ..exceptions import NotConsensusableError
from . import topology
from ._msolve import msolve

__all__ = ["Reaches", "reaches", "final_state_factors", "final_state_matrix",
           "final_state_groups"]

_memo = NetworkMemo()


@dataclass(frozen=True, repr=False)
class Reaches(Result):
    """Reaches of the quotient graph (Section III-B, Caughman & Veerman).

    Attributes
    ----------
    reaches : tuple of tuple of int
        ``R_p``: the clusters reachable from the p-th root component of the
        quotient graph; reaches are numbered by their smallest root cluster.
    exclusive : tuple of tuple of int
        ``V_p = R_p minus the union of the other reaches``.
    common : tuple of int
        ``F``: clusters in two or more reaches.
    roots : tuple of tuple of int
        The clusters of each reach's root (source strong component).
    frobenius_order : (L,) int ndarray
        Node permutation bringing L into the Frobenius form of eq. (20):
        the nodes of V_1, ..., V_m, then those of F.
    blocks : tuple of (k,) int ndarray
        Node indices of each block ``C-bar_p`` of eq. (20), in
        ``frobenius_order`` (the last entry is ``F``'s nodes, possibly empty).
    """

    reaches: tuple
    exclusive: tuple
    common: tuple
    roots: tuple
    frobenius_order: np.ndarray
    blocks: tuple

    _dict_omit = ("frobenius_order", "blocks")
    _repr_fields = ("reaches", "common")

    @property
    def n_reaches(self):
        """m, the number of reaches (= quotient spanning forest size)."""
        return len(self.reaches)


def reaches(net):
    """The reaches of the quotient graph and the Frobenius order of eq. (20).

    Parameters
    ----------
    net : ClusteredNetwork

    Returns
    -------
    Reaches

    Examples
    --------
    Clusters 0 and 1 are roots; both feed cluster 2 (the common part):

    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.zeros((6, 6))
    >>> W[0, 1] = W[1, 0] = W[2, 3] = W[3, 2] = W[4, 5] = W[5, 4] = 1
    >>> W[4, 0] = W[5, 1] = W[4, 2] = W[5, 3] = .5
    >>> r = reaches(ClusteredNetwork(W, [[0, 1], [2, 3], [4, 5]]))
    >>> r.reaches, r.exclusive, r.common
    (((0, 2), (1, 2)), ((0,), (1,)), (2,))
    """
    return _memo.get(net, "reaches", lambda: _reaches(net))


def _reaches(net):
    A = net.csr.quotient_adjacency
    _, comp, is_src = topology.quotient_condensation(net)
    counts, masks, sources = topology.reaching_source_counts(A, comp, is_src)
    rank = np.argsort(first_node_of(comp, sources), kind="stable")   # by root cluster
    masks = [masks[p] for p in rank]
    reach = tuple(tuple(np.flatnonzero(m).tolist()) for m in masks)
    excl = tuple(tuple(np.flatnonzero(m & (counts == 1)).tolist()) for m in masks)
    common = tuple(np.flatnonzero(counts >= 2).tolist())
    roots = tuple(tuple(np.flatnonzero(comp == s).tolist()) for s in sources[rank])
    order = net.cluster_order
    lab_pos = net.labels[order]
    blocks = []
    for v in excl + (common,):
        sel = np.zeros(net.n_clusters, dtype=bool)
        sel[list(v)] = True
        blocks.append(order[sel[lab_pos]])
    frob = np.concatenate(blocks) if blocks else np.zeros(0, np.intp)
    return Reaches(reaches=reach, exclusive=excl, common=common, roots=roots,
                   frobenius_order=frob, blocks=tuple(blocks))


def _check_theorem3(net):
    if not net.is_consensusable():
        raise NotConsensusableError(
            "Theorem 3 needs cluster spanning trees, but clusters "
            f"{list(net.unspanned_clusters())} cannot be spanned by one tree; "
            "no final-state matrix of eq. (24) exists")


def _cluster_weights(net, progress=True):
    """``U-bar`` (N, m): column p is 1 on ``V_p``, 0 on the other exclusive
    parts and ``-L_G,F^{-1} L_G,FR 1_p`` on the common part F -- eq. (24b) at
    the cluster level (for ``y`` solving the quotient system, ``L_F (H_F y) =
    -L_FR H_R 1_p`` by Assumption 1; ``L_G,F`` is a nonsingular M-matrix,
    Lemma 7), solved through the block-triangular form of ``L_G,F``
    (:func:`gcons_control.graph._msolve.msolve`)."""
    _check_theorem3(net)
    r = reaches(net)
    N, m = net.n_clusters, r.n_reaches
    Ub = np.zeros((N, m))
    for p, v in enumerate(r.exclusive):
        Ub[list(v), p] = 1.0
    F = np.asarray(r.common, dtype=np.intp)
    if F.size:
        Lq = net.csr.quotient_laplacian
        inF = np.zeros(N, dtype=bool)
        inF[F] = True
        rowsF = sp.csr_array(Lq[F])
        LF = sp.csr_array(rowsF[:, F])
        # rows of Pi sum to one (L_G 1 = 0): the last column is 1 minus the
        # others, and its residual is minus the sum of theirs
        k = max(m - 1, 1)
        rhs = -(rowsF[:, np.flatnonzero(~inF)] @ Ub[~inF, :k])
        Ub[F, :k] = msolve(LF, rhs, what="Theorem 3 final states (L_G on the common "
                           "part F)", progress=progress)
        if m > 1:
            Ub[F, m - 1] = 1.0 - Ub[F, :k].sum(axis=1)
    Ub.setflags(write=False)
    return Ub


def _left_null_vector(Ls, progress=True):
    """nu with nu^T Ls = 0, sum(nu) = 1, for an irreducible Laplacian block.

    ``Ls`` is a singular irreducible M-matrix, so its leading principal
    block is a nonsingular M-matrix and ``nu > 0``: fix ``nu[-1] = 1``,
    solve ``Ls[:-1, :-1]^T nu[:-1] = -Ls[-1, :-1]^T`` (through its
    block-triangular form, :func:`gcons_control.graph._msolve.msolve`),
    normalise.
    """
    s = Ls.shape[0]
    if s == 1:
        return np.ones(1)
    LT = sp.csr_array(sp.csr_array(Ls).T)
    head_rows = sp.csr_array(LT[:s - 1])
    A = sp.csr_array(head_rows[:, :s - 1])
    rhs = -head_rows[:, [s - 1]].toarray().ravel()
    head = msolve(A, rhs, what="Theorem 3 left null vector of a source component",
                  progress=progress)
    nu = np.r_[head, 1.0]
    return nu / nu.sum()


def _weights(net, progress):
    check_progress(progress)
    return _memo.get(net, "cluster_weights", lambda: _cluster_weights(net, progress))


def _factors(net, progress):
    Ub = _weights(net, progress)
    r = reaches(net)
    n, m = net.n_agents, r.n_reaches
    n_comp, comp, is_src = topology.condensation(net)
    U = Ub[net.labels]
    V = np.zeros((n, m))
    # nu_p lives on the unique source component of G inside block p
    block_of_cluster = np.full(net.n_clusters, -1, dtype=np.intp)
    for p, v in enumerate(r.exclusive):
        block_of_cluster[list(v)] = p
    sources = np.flatnonzero(is_src)
    block = block_of_cluster[net.labels[first_node_of(comp, sources)]]
    by_comp = np.argsort(comp, kind="stable")
    bounds = np.r_[0, np.cumsum(np.bincount(comp, minlength=n_comp))]
    L = net.csr.laplacian
    for s, p in zip(sources.tolist(), block.tolist()):
        S = by_comp[bounds[s]:bounds[s + 1]]
        V[S, p] = _left_null_vector(sp.csr_array(L[S][:, S]),    # a source hears only itself
                                    progress)
    U.setflags(write=False)
    V.setflags(write=False)
    return U, V


@honours_progress
def final_state_factors(net, *, progress=True):
    r"""Factors ``(U, V)`` of Theorem 3's final-state matrix, ``Pi = U @ V.T``.

    Column p of ``V`` is ``nu_p`` (the left zero-eigenvector of the block
    ``L_p`` of eq. (20), ``nu_p^T 1 = 1``; it vanishes off the root strong
    component of G inside the block); column p of ``U`` is ``mu_p = 1`` on
    the block's nodes and ``-L_F^{-1} L_{F,p} 1`` on the common part ``F``
    (eq. (24b)), computed at the cluster level.  Memory O(L m) for m
    reaches; read-only arrays.

    Both solves are with nonsingular M-matrices, through their
    block-triangular form (strong components in topological order): small
    blocks directly, large strongly connected ones by GMRES with a Jacobi
    (then incomplete-LU) preconditioner, every block's backward error
    checked against ``SOLVE_RTOL = 1e-12``.

    Parameters
    ----------
    net : ClusteredNetwork
    progress : bool
        Show a progress bar on long solves (default True).

    Returns
    -------
    U, V : (L, m) ndarray

    Raises
    ------
    NotEquitableError, NotConsensusableError
    ConvergenceError
        A block's iterative solve misses its backward-error target.

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    >>> U, V = final_state_factors(ClusteredNetwork(W, [[0, 1], [2, 3]]))
    >>> U.ravel(), V.ravel()
    (array([1., 1., 1., 1.]), array([0.5, 0.5, 0. , 0. ]))
    """
    check_progress(progress)
    return _memo.get(net, "factors", lambda: _factors(net, progress))


@honours_progress
def final_state_groups(net, *, row_tol=None, progress=True):
    """Clusters that share a final consensus state under Theorem 3.

    Two nodes end at the same state for every ``x(0)`` iff their rows of
    ``Pi`` coincide, iff their rows of ``U`` do (the ``nu_p`` have disjoint
    supports).  The clusters' rows (``U-bar``, entries in [0, 1]) are
    grouped by single linkage (:func:`gcons_control._grouping.group_close`)
    within ``row_tol`` times the largest row norm (default ``1e-9``).

    Parameters
    ----------
    net : ClusteredNetwork
    row_tol : float, optional
    progress : bool
        Show a progress bar on long solves (default True).

    Returns
    -------
    tuple of tuple of int
        Groups of cluster indices, each sorted, ordered by first cluster.

    Raises
    ------
    NotEquitableError, NotConsensusableError

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.zeros((6, 6))
    >>> W[0, 1] = W[1, 0] = W[2, 3] = W[3, 2] = W[4, 5] = W[5, 4] = 1
    >>> W[4, 0] = W[5, 1] = W[4, 2] = W[5, 3] = .5
    >>> final_state_groups(ClusteredNetwork(W, [[0, 1], [2, 3], [4, 5]]))
    ((0,), (1,), (2,))
    """
    row_tol = check_tol(row_tol, "row_tol", ROW_RTOL)
    Ub = _weights(net, progress)
    return group_close(Ub, row_tol * float(np.abs(Ub).max(initial=0.0)))


@honours_progress
def final_state_matrix(net, *, dense_limit=None, progress=True):
    r"""Theorem 3's ``Pi``: ``x(t) -> (Pi (x) e^{At}) x(0)``, eq. (24).

    In the user's node order; ``Pi`` is idempotent, ``L @ Pi == 0`` and its
    rows sum to one; for single integrators it is ``lim_{t->inf}
    expm(-L t)``.  Dense ``(L, L)``; use :func:`final_state_factors` for
    large networks.

    Parameters
    ----------
    net : ClusteredNetwork
    dense_limit : int, optional
    progress : bool
        Show a progress bar on long solves (default True).

    Returns
    -------
    (L, L) ndarray

    Raises
    ------
    NotEquitableError, NotConsensusableError, DenseTooLargeError

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    >>> final_state_matrix(ClusteredNetwork(W, [[0, 1], [2, 3]]))
    array([[0.5, 0.5, 0. , 0. ],
           [0.5, 0.5, 0. , 0. ],
           [0.5, 0.5, 0. , 0. ],
           [0.5, 0.5, 0. , 0. ]])
    """
    check_dense_size(net.n_agents, what="final_state_matrix()",
                     alternative="net.final_state_factors()", dense_limit=dense_limit)
    U, V = final_state_factors(net, progress=progress)
    return U @ V.T
