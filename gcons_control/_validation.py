"""Argument checks shared by every layer (private): one rule per kind of argument.

Each check runs before any work, raises a class from
:mod:`gcons_control.exceptions` naming the argument, and never modifies the
caller's data.  Imports numpy and scipy only.
"""

import math
import numbers
import operator
from inspect import getattr_static

import numpy as np
import scipy.sparse as sp

from ._results import read_only
from ._routes import uniform_step
from ._stability import eigenvalue_margins, hurwitz_margin, schur_margin
from .exceptions import (DimensionError, HurwitzWarning, ParameterError, ParameterTypeError,
                         SamplingWarning, warn)

__all__ = []


def _real_number(value, name):
    """``value`` as a float if it is a real number (never a bool or str), else ParameterTypeError."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ParameterTypeError(f"{name} must be a real number, got {value!r} "
                                 f"({type(value).__name__})")
    return float(value)


def check_real(value, name, *, minimum=None, maximum=None):
    """``value`` as a finite float within ``[minimum, maximum]`` (either optional)."""
    value = _real_number(value, name)
    if not math.isfinite(value):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    if minimum is not None and value < minimum:
        raise ParameterError(f"{name} must be >= {minimum}, got {value!r}")
    if maximum is not None and value > maximum:
        raise ParameterError(f"{name} must be <= {maximum}, got {value!r}")
    return value


def check_positive(value, name):
    """``value`` as a finite float > 0 (a real number as in :func:`check_real`)."""
    value = _real_number(value, name)
    if not math.isfinite(value) or value <= 0:
        raise ParameterError(f"{name} must be finite and > 0, got {value!r}")
    return value


def check_tol(tol, name, default):
    """A tolerance: ``default`` for None, else a finite float >= 0."""
    if tol is None:
        return default
    tol = _real_number(tol, name)
    if not math.isfinite(tol) or tol < 0:
        raise ParameterError(f"{name} must be finite and >= 0, got {tol!r}")
    return tol


def check_int(value, name, *, minimum=None, optional=False, error=ParameterError):
    """``value`` as a Python int >= ``minimum`` (not a bool or float; None passes
    with ``optional``); below ``minimum`` raises ``error``."""
    if optional and value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        none = " or None" if optional else ""
        raise ParameterTypeError(f"{name} must be an integer{none}, got {value!r} "
                                 f"({type(value).__name__})")
    value = operator.index(value)
    if minimum is not None and value < minimum:
        raise error(f"{name} must be >= {minimum}, got {value}")
    return value


def check_bool(value, name):
    """``value`` as a bool: True or False (Python or numpy), nothing else."""
    if not isinstance(value, (bool, np.bool_)):
        raise ParameterTypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_progress(progress):
    """The ``progress`` switch of every long call (:func:`check_bool`)."""
    return check_bool(progress, "progress")


def check_choice(value, name, choices):
    """``value`` if it is one of the strings ``choices``, else a ParameterError naming it."""
    if not isinstance(value, str) or value not in choices:
        raise ParameterError(f"{name} must be one of {', '.join(map(repr, choices))}; "
                             f"got {value!r}")
    return value


def check_range(value, name):
    """A pair ``(low, high)`` of finite reals with ``0 < low <= high``."""
    try:
        low, high = value
    except (TypeError, ValueError):
        raise ParameterTypeError(f"{name} must be a pair (low, high), got {value!r}") from None
    low = check_real(low, f"{name}[0]")
    high = check_real(high, f"{name}[1]")
    if not 0.0 < low <= high:
        raise ParameterError(f"{name} must satisfy 0 < low <= high, got ({low}, {high})")
    return low, high


def check_seed(seed, name="seed"):
    """A ``numpy.random.Generator`` from ``seed`` (None, an int >= 0, a
    ``SeedSequence`` or a Generator; a bool is refused)."""
    if isinstance(seed, (bool, np.bool_)):
        raise ParameterTypeError(
            f"{name} must be None, an int or a numpy.random.Generator, got {seed!r}")
    try:
        return np.random.default_rng(seed)
    except (TypeError, ValueError) as exc:
        raise ParameterTypeError(
            f"{name} must be None, a non-negative int or a numpy.random.Generator, "
            f"got {seed!r} ({exc})") from None


def as_adjacency(adjacency, *, name="adjacency", self_loops="raise"):
    """``(csr, dense_or_None)``: read-only float64 copies of a valid adjacency
    (canonical CSR without explicit zeros; the dense copy for dense input),
    neither sharing memory with ``adjacency``."""
    if self_loops not in ("raise", "ignore"):
        raise ParameterError(
            f"self_loops must be 'raise' or 'ignore', got {self_loops!r}")
    sparse = sp.issparse(adjacency)
    if not sparse:
        if isinstance(adjacency, (str, bytes)) or adjacency is None:
            raise ParameterTypeError(
                f"{name} must be an array_like or a scipy.sparse matrix, "
                f"got {type(adjacency).__name__}")
        try:
            adjacency = np.array(adjacency, copy=True)
        except Exception as exc:  # ragged lists and the like
            raise ParameterError(f"{name} is not a rectangular array: {exc}") from None
    if adjacency.dtype.kind not in "biuf":  # (dok has no .data)
        raise ParameterError(
            f"{name} must have real numeric weights, got dtype {adjacency.dtype}")
    if adjacency.ndim != 2:
        raise DimensionError(f"{name} must be 2-D (L, L), got {adjacency.ndim}-D with "
                             f"shape {adjacency.shape}")
    shape = tuple(adjacency.shape)
    if shape[0] != shape[1]:
        raise DimensionError(f"{name} must be square (L, L), got shape {shape}")
    if shape[0] == 0:
        raise ParameterError(f"{name} must have at least one node, got shape {shape}")
    dense = None
    if sparse:
        # may share the caller's buffers: copied before any change, or once
        # at the end
        csr = sp.csr_array(adjacency, dtype=np.float64)
        shared = True
        lo, hi = _extremes(csr.data)
        if not (lo > 0 and csr.has_canonical_format):         # (lo > 0: no explicit zero)
            csr = csr.copy()
            shared = False
            csr.sum_duplicates()
            csr.eliminate_zeros()
            lo, hi = _extremes(csr.data)
        _check_values(csr.data, name, lo, hi)
    else:
        dense = adjacency.astype(np.float64, copy=False)
        lo, hi = _extremes(dense)
        _check_values(dense, name, lo, hi)
        csr = sp.csr_array(dense)
        shared = False
    diag = csr.diagonal()
    loops = np.flatnonzero(diag)
    if loops.size:
        if self_loops == "raise":
            shown = ", ".join(str(int(i)) for i in loops[:10])
            more = f" and {loops.size - 10} more" if loops.size > 10 else ""
            raise ParameterError(
                f"{name} has nonzero diagonal entries (self-loops) at nodes "
                f"{shown}{more}; a self-loop w_ll multiplies x_l - x_l = 0 in "
                f"eq. (2), so pass self_loops='ignore' to drop them")
        csr = csr.copy()
        shared = False
        csr.setdiag(0.0)
        csr.eliminate_zeros()
        if dense is not None:
            np.fill_diagonal(dense, 0.0)
    _check_in_degrees(csr, name, hi)
    if shared:
        csr.data, csr.indices, csr.indptr = (csr.data.copy(), csr.indices.copy(),
                                             csr.indptr.copy())
    return read_only(csr), None if dense is None else read_only(dense)


def _extremes(values):
    """``(min, max)`` of an array by two reductions (NaN if it holds one; 0 if empty)."""
    return (values.min(), values.max()) if values.size else (0.0, 0.0)


def _check_in_degrees(csr, name, top):
    """Refuse finite weights whose row sum (an in-degree) overflows to inf
    (``top``: the largest weight)."""
    limit = np.finfo(np.float64).max / 2
    with np.errstate(over="ignore"):
        # nonnegative weights: no row sum comes near overflow
        if float(top) * csr.nnz <= limit or csr.data.sum() <= limit:
            return
    rows = np.flatnonzero(np.diff(csr.indptr))
    with np.errstate(over="ignore"):
        degree = np.add.reduceat(csr.data, csr.indptr[rows])
    bad = rows[~np.isfinite(degree)]
    if bad.size:
        raise ParameterError(
            f"{name}: the in-degree (sum of in-weights) of node {int(bad[0])} overflows "
            f"a 64-bit float ({bad.size} node(s)); rescale the weights (scaling every "
            "weight by c and delta by 1/c changes no result)")


def _check_values(values, name, lo, hi):
    """Refuse NaN, inf and negative weights (``lo``, ``hi``: :func:`_extremes`)."""
    if lo >= 0 and hi < np.inf:
        return
    bad = ~np.isfinite(values)
    if bad.any():
        raise ParameterError(f"{name} contains {int(bad.sum())} NaN or infinite weight(s)")
    neg = values < 0
    if neg.any():
        raise ParameterError(
            f"{name} contains {int(neg.sum())} negative weight(s) (min "
            f"{values.min():g}); the paper's graphs are nonnegative")


def as_float_array(M, name, *, strict_dtype=False):
    """A float64 copy of ``M`` (complex, NaN and inf refused); anything numpy casts
    to float, or with ``strict_dtype`` only bool, integer and float dtypes."""
    if sp.issparse(M):
        M = M.toarray()
    try:
        arr = np.array(M, dtype=None, copy=True)
    except (TypeError, ValueError) as exc:  # ragged nested lists etc.
        raise ParameterTypeError(f"{name} must be a real array_like, got "
                        f"{type(M).__name__}") from exc
    if np.iscomplexobj(arr):
        raise ParameterError(f"{name} must be real, got a complex array")
    if strict_dtype and arr.dtype.kind not in "biuf":
        raise ParameterTypeError(f"{name} must be a real numeric array_like, got "
                        f"dtype {arr.dtype}")
    try:
        arr = arr.astype(float, copy=False)
    except (TypeError, ValueError) as exc:
        raise ParameterTypeError(f"{name} must be a real numeric array_like, got "
                        f"dtype {arr.dtype}") from exc
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite (found NaN or inf)")
    return arr


def shape_error(name, expected, found):
    """The DimensionError of a matrix argument with the wrong shape."""
    return DimensionError(
        f"Incompatible dimensions of {name} matrix; expected {expected} "
        f"but found {found}")


def as_matrix(M, name, *, vector="column", strict_dtype=False):
    """Float 2-D copy of ``M``; a 1-D ``M`` becomes a column or a row
    (as ``control.StateSpace`` does for ``B`` and ``C``), a scalar 1 x 1.
    ``strict_dtype`` as in :func:`as_float_array`."""
    arr = as_float_array(M, name, strict_dtype=strict_dtype)
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    elif arr.ndim == 1:
        arr = arr.reshape(-1, 1) if vector == "column" else arr.reshape(1, -1)
    elif arr.ndim != 2:
        raise DimensionError(
            f"{name} must be a 2-D array, found {arr.ndim} dimensions "
            f"(shape {arr.shape})")
    return arr


def check_state_matrix(A, *, strict_dtype=False):
    """Float copy of the agent matrix ``A`` of eq. (1), square (n, n), n >= 1."""
    A = as_matrix(A, "A", vector="row", strict_dtype=strict_dtype)
    if A.shape[0] != A.shape[1] or A.shape[0] == 0:
        n = max(A.shape[0], 1)
        raise shape_error("A", f"a square (n, n) array with n >= 1, e.g. "
                          f"({n}, {n})", A.shape)
    return A


def check_plant(A, B, *, strict_dtype=False):
    """Float copies ``(A, B)`` of the agent model (1): ``A`` (n, n),
    ``B`` (n, n_u) with n_u >= 1 (a 1-D ``B`` is read as a column)."""
    A = check_state_matrix(A, strict_dtype=strict_dtype)
    n = A.shape[0]
    B = as_matrix(B, "B", vector="column", strict_dtype=strict_dtype)
    if B.shape[0] != n or B.shape[1] == 0:
        raise shape_error("B", f"({n}, n_u) with n_u >= 1", B.shape)
    return A, B


def check_dt(dt, name="dt"):
    """The sampling time as python-control means it: ``0`` (also None, False),
    ``True`` (discrete, unspecified period) or a positive float."""
    if dt is None or dt is False:
        return 0
    if dt is True:
        return True
    if isinstance(dt, numbers.Real) and not isinstance(dt, bool):
        dt = float(dt)
        if dt == 0:
            return 0
        if math.isfinite(dt) and dt > 0:
            return dt
    raise ParameterError(
        f"{name} must be 0 (continuous time), True or a positive number (discrete "
        f"time with that sampling period), as in python-control; got {dt!r}")


def is_discrete(dt):
    """True for a discrete-time ``dt`` (as returned by :func:`check_dt`)."""
    return dt is True or (dt is not None and dt is not False and dt != 0)


def check_agent(A, B=None, dt=None, *, strict_dtype=False, need_B=True):
    """The agent model (1) as float copies ``(A, B, dt)``: ``A`` a state matrix, or
    a ``StateSpace`` (then ``B`` is None and a given ``dt`` must agree with its own)."""
    if hasattr(A, "A") and hasattr(A, "B") and hasattr(A, "dt") \
            and not isinstance(A, np.ndarray):
        sys = A
        if B is not None:
            raise ParameterError(
                "B must be None when A is a StateSpace agent model (its B is used)")
        sys_dt = check_dt(sys.dt, "the agent model's dt")
        if dt is not None and check_dt(dt) != sys_dt:
            raise ParameterError(
                f"dt={dt!r} disagrees with the agent model's dt={sys.dt!r}; pass one")
        A, B, dt = np.asarray(sys.A), np.asarray(sys.B), sys_dt
        bare = False
    else:
        bare, explicit, dt = True, dt is not None, check_dt(dt)
    if need_B and B is None:
        raise ParameterTypeError("B (the agent input matrix) is required")
    if B is None:
        A = check_state_matrix(A, strict_dtype=strict_dtype)
    else:
        A, B = check_plant(A, B, strict_dtype=strict_dtype)
    if bare:
        warn_if_sampling_slip(A, dt, explicit)
    return A, B, dt


def warn_if_sampling_slip(A, dt, explicit=True):
    """SamplingWarning when bare matrices do not look like the time domain ``dt`` says."""
    # a sampling that follows every mode has mu != 0, |arg mu| <= 1, log|mu| <= 1,
    # each within the eigenvalue's own error bound (e^{+-i}, the oscillator sampled
    # at h = 1, is on the edge, not outside); without any dt, spectra all in
    # |log mu| <= 1, not all inside the unit circle and not all real look sampled
    # (real spectra cannot tell)
    mu, err = (v[0] for v in eigenvalue_margins(np.asarray(A)[None]))
    r = np.abs(mu)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(r > 0, err / r, np.inf)
        ok = (r > err) & (np.abs(np.angle(mu)) <= 1 + rel) & (np.log(r) <= 1 + rel)
    if is_discrete(dt) and not ok.all():
        bad = mu[~ok][:3]
        warn(
            f"A is read as the sampled matrix of x[k+1] = A x[k] + B u[k] (dt={dt!r}), but "
            f"its eigenvalue(s) {np.round(bad, 4).tolist()} cannot come from a sampling "
            "that follows every mode (0, an angle above 1 rad per step, or growth above "
            "e per step): these look like continuous-time matrices.  Bare arrays with dt "
            "must already be the sampled ones; sample first: "
            "agent = control.c2d(control.ss(A, B, C, D), dt), and pass agent",
            SamplingWarning)
    elif not is_discrete(dt) and not explicit and np.all(np.abs(np.log(mu + (mu == 0))) <= 1) \
            and np.any(np.abs(mu) >= 1) and np.any(mu.imag != 0):
        warn(
            f"A is read as continuous time (x' = A x + B u, no dt), but its eigenvalues "
            f"{np.round(mu[:3], 4).tolist()} all lie near +1 in the right half-plane, as "
            "a sampled matrix's do: if these are sampled matrices pass dt=h (or a "
            "discrete control.StateSpace); pass dt=0 to say they are continuous",
            SamplingWarning)


def check_system(A, B, K, *, strict_dtype=False):
    """Float copies ``(A, B, K)``: :func:`check_plant` and the required gain ``K`` (n_u, n)."""
    A, B = check_plant(A, B, strict_dtype=strict_dtype)
    if K is None:
        raise ParameterTypeError("K (the controller gain) is required")
    K = as_matrix(K, "K", vector="row", strict_dtype=strict_dtype)
    if K.shape != (B.shape[1], A.shape[0]):
        raise shape_error("K", (B.shape[1], A.shape[0]), K.shape)
    return A, B, K


def check_delta(delta):
    """``delta`` as a finite float > 0."""
    return check_positive(delta, "delta (the coupling strength of eq. (2))")


def check_network(net, *, equitable=True, name="net"):
    """``net`` if it is a ClusteredNetwork (duck-typed; else a ParameterTypeError
    saying how to build one) satisfying Assumption 1 when ``equitable``."""
    # looked up without running a property (net.laplacian would build a copy)
    if not all(getattr_static(net, a, None) is not None
               for a in ("check_equitable", "laplacian", "clusters")):
        kind = type(net)
        what = f"{kind.__module__}.{kind.__name__}" if kind.__module__ != "builtins" \
            else kind.__name__
        if kind.__module__.split(".")[0] == "networkx":
            hint = ("; build one with ClusteredNetwork.from_networkx(G, clusters) "
                    "(clusters: a node attribute name, a {node: label} mapping or "
                    "lists of nodes)")
        elif isinstance(net, np.ndarray) or sp.issparse(net) or isinstance(net, (list, tuple)):
            hint = ("; build a ClusteredNetwork(adjacency, clusters) first "
                    "(adjacency[l, k] = weight of the edge k -> l)")
        else:
            hint = ""
        raise ParameterTypeError(
            f"{name} must be a gcons_control.ClusteredNetwork, got {what}{hint}")
    if equitable:
        net.check_equitable()
    return net


def check_x0(x0, L, n, name="x0"):
    """Float copy, shape (L, n) (agent by agent), of an initial state given
    as (L, n) or stacked (n L,)."""
    arr = as_float_array(x0, name)
    if arr.shape == (L, n) or arr.shape == (L * n,):
        return arr.reshape(L, n)
    raise DimensionError(
        f"Incompatible dimensions of {name}; expected ({L}, {n}) (agents x "
        f"states) or ({L * n},) (stacked) but found {arr.shape}")


def check_timepts(timepts, *, equal=False):
    """Float copy of strictly increasing 1-D time points (equally spaced with ``equal``)."""
    t = as_float_array(timepts, "timepts")
    if t.ndim != 1 or t.size < 1:
        raise DimensionError(
            f"timepts must be a 1-D array of time points, found shape "
            f"{t.shape}")
    if t.size > 1 and np.any(np.diff(t) <= 0):
        raise ParameterError("timepts must be strictly increasing")
    if equal and uniform_step(t) is None:
        raise ParameterError(
            "timepts must be equally spaced (control.initial_response "
            "requires it), e.g. numpy.linspace(0, T, num); use "
            "method='krylov' (in discrete time method='recursion') for other grids")
    return t


def warn_if_stable(A, dt=0, tol=None):
    """HurwitzWarning when ``A`` is Hurwitz (Schur for a discrete ``dt``): the
    trivial case of Section II-C.  Returns whether it warned."""
    if not is_discrete(dt):
        hurwitz, abscissa = hurwitz_margin(A, tol)
        if hurwitz:
            warn(
                f"A is Hurwitz (spectral abscissa {abscissa:.6g}): "
                "every agent converges to zero without any coupling, the trivial "
                "case Liu & Wong exclude (Section II-C); results are computed "
                "anyway", HurwitzWarning)
        return hurwitz
    schur, radius = schur_margin(A, tol)
    if schur:
        warn(
            f"A is Schur (spectral radius {radius:.6g}): every agent converges "
            "to zero without any coupling, the trivial case Liu & Wong exclude "
            "(Section II-C, in discrete time); results are computed anyway",
            HurwitzWarning)
    return schur
