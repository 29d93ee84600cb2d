"""The tolerance rules (private): every default tolerance, once, and its table.

Every decision the package makes about numbers -- *equal?*, *zero?*,
*Hurwitz?*, *Schur?*, *equitable?*, *too large to be dense?* -- uses a
default defined here.  Each tolerance is relative to the quantity it
compares; none has an absolute floor such as ``max(1, .)``, so scaling
every weight by ``c`` and ``delta`` by ``1 / c`` changes no decision, and
what combinatorics knows exactly (the number of zero eigenvalues, Lemma 1)
is never re-decided by a threshold.

Tolerance rules
---------------
=========================  ====================================================  =============================  ===========  ==============
decision                   what is compared                                      against (scale)                default      keyword
=========================  ====================================================  =============================  ===========  ==============
Assumption 1 (equitable)   spread ``max - min`` of the in-weights                ``eep_tol *`` the largest of   ``1e-9``     ``eep_tol``
                           ``w(l, C_j)`` over the nodes ``l`` of ``C_i``         those in-weights (per pair)
                           (a node without an edge from ``C_j`` counts 0)
zero eigenvalue            never by a threshold: Lemma 1 gives the count          --                             exact        --
                           (spanning-forest sizes); the ``k`` eigenvalues
                           nearest 0 are the zero ones (:func:`deflate_zeros`;
                           per block :func:`deflate_zeros_grouped`)
zero (cross-check only)    ``|lambda|`` of each eigenvalue of a strong           ``zero_tol * ||block||_1``     ``1e-8``     ``zero_tol``
                           component's diagonal block                            of that block
equal eigenvalues          ``|lambda_i - lambda_j|``                             ``eig_tol * max(|lambda_i|,    ``1e-9``     ``cluster_tol``
                                                                                 |lambda_j|) + 100 eps ||M||_F
                                                                                 (1/s_i + 1/s_j)``, ``s`` the
                                                                                 reciprocal condition numbers;
                                                                                 ``100 eps^(1/k) ||M||_F`` at
                                                                                 most for a cluster of ``k``
Hurwitz                    ``max Re sigma(M)``                                   ``< -tol * ||M||_2``           ``1e-12``    ``tol``
Schur (discrete time)      ``max |sigma(M)|``                                    ``< 1 - tol * ||M||_2``        ``1e-12``    ``tol``
equal rows (final states)  ``||u_i - u_j||_inf`` of Theorem 3's cluster         ``row_tol *`` the largest      ``1e-9``     ``row_tol``
                           weights (single linkage)                              row norm
real generalized           ``|Im d|``                                            ``imag_tol * |d|``             ``1e-6``     ``imag_tol``
eigenvalue (candidates)
Krylov invariant subspace  ``||p||`` after orthogonalizing ``p = M v``,          ``1e-13 * ||M||_1``            --           --
                           ``||v|| = 1``
Krylov accuracy            a posteriori error estimate per window                ``rtol * ||x(t)||`` per        ``1e-10``    ``rtol``
                                                                                 unit time over the horizon
ARPACK residual            ``||M v - lambda v|| / ||v||``                        ``1e-6 * ||M||``               --           --
M-matrix solve (Theorem 3  ``||b - M x||_inf`` per strong-component block        ``SOLVE_RTOL * (||M||_inf      ``1e-12``    --
final states)              (direct or GMRES, ``graph/_msolve.py``)               ||x||_inf + ||b||_inf)``
dense size                 side ``n`` of a dense matrix the package forms        ``DENSE_LIMIT = 3000``         3000         ``dense_limit``
Jordan index (nilpotent)   ``||N^q||_2`` of ``N = T11 - c I`` (a cluster's       ``1e-8 * ||M||_2^q`` (``M``    ``1e-8``     --
                           Schur block minus its centre)                         the matrix)
Riccati solution           ``||A^T P + P A - P B R^-1 B^T P + Q||_F``            ``1e-8 *`` the sum of the      ``1e-8``     --
                                                                                 terms' Frobenius norms; and
                                                                                 ``lambda_min(P) > 0``
uniform time grid          ``max |t_{k+1} - t_k - h|``, ``h`` the mean step      ``1e-10 * h``                  ``1e-10``    --
Krylov small exponential   ``cond(W)`` of the eigenvectors of the Hessenberg     ``KRYLOV_EIG_SAFETY * rtol     ``0.01``     --
(eigendecomposition)       ``H`` (else one ``expm`` per time)                    / eps``
modal simulation           ``cond(V)`` of the eigenvectors of ``L``              ``MODAL_COND_LIMIT``           ``1e5``      --
simulate(method="auto")    the number of states ``n L`` (a route, not a          ``AUTO_SIMULATION_STATES``     (24, 200)    ``method``
                           tolerance): dense ``initial_response`` inside the
                           measured range on a uniform grid, Krylov otherwise
equal projector rows       as "equal rows" (``asymptotic_pattern``)              largest row norm               ``1e-7``     ``row_tol``
equal cluster states       as "equal rows" (``consensus_groups``)                ``max_l ||x_l(T)||_2``         ``1e-3``     ``group_tol``
sampled time point         ``|t / h - k|``, ``k = round(t / h)``                 ``GRID_RTOL * max(|k|, 1)``    ``1e-10``    --
(discrete time)            (:func:`sample_steps`)                                (in units of ``h``)
simulate(dt=h, "auto")     the number of states ``n L`` (a route): dense         ``AUTO_DISCRETE_STATES``       (1, 100)     ``method``
                           python-control inside the range on a uniform grid,
                           the sparse recursion otherwise
simulate(U=..., "auto")    the number of states ``n L`` (a route): dense         ``AUTO_FORCED_STATES``         (1, 500)     ``method``
                           ``forced_response`` inside the range on a uniform
                           grid, Krylov with the input otherwise
=========================  ====================================================  =============================  ===========  ==============

This module imports the standard library only.
"""

__all__ = []


#: Assumption 1: the spread of the in-weights from cluster j over the nodes
#: of cluster i must be at most ``EEP_RTOL`` times the largest of them.
EEP_RTOL = 1e-9

#: Cross-check only: an eigenvalue of a strong component's block counts as
#: zero when ``|lambda| <= ZERO_RTOL * ||block||_1``.
ZERO_RTOL = 1e-8

#: Equal eigenvalues: relative part of the rule of :func:`eigenvalue_groups`.
EIG_RTOL = 1e-9

#: Equal eigenvalues: multiple of the first-order error bound
#: ``eps ||M||_F / s_i`` (``s_i`` the reciprocal condition number).
EIG_COND_FACTOR = 100.0

#: Hurwitz / Schur margin relative to the matrix norm.
HURWITZ_RTOL = 1e-12

#: Realness of a generalized eigenvalue (candidate crossings).
IMAG_RTOL = 1e-6

#: Krylov: ``||p|| <= BREAKDOWN_RTOL * ||M||_1`` for the product of M with a
#: unit vector after orthogonalization means an invariant subspace.
BREAKDOWN_RTOL = 1e-13

#: Krylov accuracy target (relative to the propagated state).
KRYLOV_RTOL = 1e-10

#: ARPACK: accepted eigenpair residual relative to the operator's norm.
ARPACK_RTOL = 1e-6

#: Largest side of a dense matrix the package forms (and the largest
#: number of states of a dense ``control.StateSpace``); overridable per
#: call with ``dense_limit=``.
DENSE_LIMIT = 3000

#: ``method="auto"`` spectral routines use dense LAPACK up to this size.
AUTO_DENSE_SIZE = 1500

#: Equal rows of Theorem 3's final-state weights (entries in [0, 1]):
#: ``||u_i - u_j||_inf <= ROW_RTOL *`` the largest row norm.
ROW_RTOL = 1e-9

#: Jordan index: ``||(T11 - c I)^q||_2 <= NILPOTENT_RTOL * ||M||_2^q`` ends
#: the powers (:func:`nilpotency_index`).
NILPOTENT_RTOL = 1e-8

#: Riccati solution check (:func:`riccati_residual`): relative residual.
RICCATI_RTOL = 1e-8

#: A time grid is uniform when every step is within ``GRID_RTOL * h`` of
#: the mean step ``h`` (:func:`uniform_step`).
GRID_RTOL = 1e-10

#: Krylov: the small exponential ``e^{tau H} e_1`` is evaluated by an
#: eigendecomposition ``H = W diag(mu) W^-1`` only when
#: ``cond(W) * eps <= KRYLOV_EIG_SAFETY * rtol`` (its round-off then stays a
#: hundredth of the accuracy target), else by ``expm`` per time.
KRYLOV_EIG_SAFETY = 0.01

#: ``simulate(method="modal")`` needs ``cond(V) <= MODAL_COND_LIMIT`` for
#: the eigenvectors ``V`` of ``L`` (its error is about ``cond(V) eps``).
MODAL_COND_LIMIT = 1e5

#: Measured crossovers of ``simulate(method="auto")`` (see
#: :func:`simulation_route`): python-control's dense ``initial_response``
#: is faster than the Krylov integrator only for ``lo <= n L <= hi``
#: states on a uniform grid.  Measured with ``benchmarks/
#: measure_simulate_crossover.py`` (1-state agents, harmonic oscillators
#: n = 2, a 3-state agent, a 6-state chain of oscillators; 1001 points on
#: [0, 20]; L = 2 .. 1000; median CPU time of 7-15 interleaved runs, one
#: BLAS thread): up to 20 states one exact Krylov window (the whole space,
#: ``n L <= krylov_dim``) beats python-control's overhead (1.6x at 8-10
#: states, 1.07x at 20, 0.95x at 24); the dense route wins from 24 up to
#: 200 states (n = 2: dense / Krylov time 0.88 at 200, 1.7 at 300; n = 6:
#: 0.82 at 240, 1.2 at 300); above, the Krylov integrator wins by 22x at
#: 1000 and 83x at 2000 states.
AUTO_SIMULATION_STATES = (24, 200)

#: Default ``row_tol`` of ``asymptotic_pattern`` (rows of a spectral
#: projector, relative to its largest row norm).
PATTERN_ROW_RTOL = 1e-7

#: Default ``group_tol`` of ``consensus_groups`` (cluster states relative
#: to the largest agent state).
GROUP_RTOL = 1e-3

#: M-matrix solves of Theorem 3's final states (``graph/_msolve.py``): the
#: normwise backward error ``||b - M x||_inf / (||M||_inf ||x||_inf +
#: ||b||_inf)`` of every strong-component block's solve must be at most this.
SOLVE_RTOL = 1e-12





#: Measured crossover of ``simulate(dt=h, method="auto")`` (see
#: :func:`discrete_route`): python-control's dense ``initial_response`` /
#: ``forced_response`` (``scipy.signal.dlsim``, a Python loop of dense
#: ``(n L)^2`` products) against the recursion ``x(k+1) = M x(k)`` with the
#: sparse Kronecker operator.  ``(lo, hi)``: the dense route is faster
#: only for ``lo <= n L <= hi`` states on a uniform grid.  Measured with
#: ``benchmarks/measure_simulate_crossover.py --discrete`` (agents n = 1,
#: 2, 3, 6 sampled by ``control.c2d``, 1000 steps, one BLAS thread): dense
#: / recursion time 0.6-0.75 up to 60 states, 0.94-0.99 at 90-100, 1.4 at
#: 150-180, 7 at 400, 85 at 2000.
AUTO_DISCRETE_STATES = (1, 100)

#: Measured crossover of ``simulate(U=..., method="auto")`` with an
#: exogenous input (see :func:`forced_route`): python-control's dense
#: ``forced_response`` against the Krylov integrator with the input's
#: coefficients appended to the Arnoldi block.  ``(lo, hi)`` as for
#: :data:`AUTO_SIMULATION_STATES`.  Measured with
#: ``benchmarks/measure_simulate_crossover.py --inputs`` (an input per
#: agent, ``sin(w_l t)``: a new linear piece at every one of the 1001 time
#: points, the Krylov integrator's worst case; n = 1, 2, 3, 6; one BLAS
#: thread): dense / Krylov time 0.02 at 20 states, 0.12 at 200, 0.57 at
#: 400, 1.0 at 500 (n = 2) and 1.05 at 600 (n = 6), 4.8 at 1000, 9.3 at
#: 1400 (and 15x at 2000 in ``bench_simulation.py``).
AUTO_FORCED_STATES = (1, 500)
