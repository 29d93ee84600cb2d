"""Agents as python-control systems with a network port.

An agent is a linear `control.StateSpace` whose *port* -- inputs ``w`` and as
many outputs ``z`` -- the network closes as ``w_l = delta sum_k w_lk (z_k -
z_l)``; its other inputs ``d`` and outputs ``y`` stay exogenous.  By Lemma 2
the closed loop splits into the modes ``A - sigma B_w C_z``, ``sigma = delta
lambda``; the paper's protocol (2) is the agent ``control.ss(A, B, K, 0)``.

Every protocol function takes the agent first, in one of two forms (as
`control.lqr` takes ``(sys, Q, R)`` and ``(A, B, Q, R)``):

* ``func(agent, ...)``: a `control.StateSpace`, `control.TransferFunction`
  or :class:`AgentPort` (a system's port is every input and output; choose
  it with :func:`agent_port`); the agent carries its ``dt``.
* ``func(A, B, K, ...)``: the paper's arrays, also ``func(plant, None, K,
  ...)`` with a plant's ``A``, ``B`` and ``dt``.
"""

from dataclasses import dataclass, field

import numpy as np

import control

from .._validation import check_agent, check_dt, check_system, is_discrete
from ..exceptions import DimensionError, GconsWarning, ParameterError, ParameterTypeError, warn

__all__ = ["AgentPort", "agent_port"]


@dataclass(frozen=True, eq=False)
class AgentPort:
    """A linear agent split into its network port and its exogenous signals.

    Attributes
    ----------
    A : ndarray, shape (n, n)
        State matrix.
    B_w, C_z, D_zw : ndarray
        Port blocks: ``B_w`` (n, m), ``C_z`` (m, n), ``D_zw`` (m, m).
    B_d, C_y, D_yd, D_yw, D_zd : ndarray
        Exogenous blocks; empty when the agent has none.
    dt : 0, True or float
        Time domain, python-control's meaning.
    port_inputs, port_outputs, exogenous_inputs, exogenous_outputs : tuple of str
        The agent's signal names in each block.
    sys : control.StateSpace
        The agent (after `control.tf2ss` for a transfer function).
    """

    A: np.ndarray
    B_w: np.ndarray
    C_z: np.ndarray
    D_zw: np.ndarray
    B_d: np.ndarray
    C_y: np.ndarray
    D_yd: np.ndarray
    D_yw: np.ndarray
    D_zd: np.ndarray
    dt: object
    port_inputs: tuple
    port_outputs: tuple
    exogenous_inputs: tuple
    exogenous_outputs: tuple
    sys: object = field(repr=False)

    @property
    def n_states(self):
        """Number of agent states ``n``."""
        return self.A.shape[0]

    @property
    def n_port(self):
        """Number of port signals ``m``."""
        return self.B_w.shape[1]

    @property
    def discrete(self):
        """True for a discrete-time agent."""
        return is_discrete(self.dt)

    def mode_matrix(self, sigma):
        """``A - sigma B_w C_z``, the mode of ``sigma = delta lambda``."""
        return self.A - sigma * (self.B_w @ self.C_z)

    def port_system(self):
        """The port loop ``w -> z`` as a `control.StateSpace` (its feedback by ``sigma`` is the mode)."""
        return control.StateSpace(self.A, self.B_w, self.C_z, self.D_zw, self.dt,
                                  inputs=list(self.port_inputs),
                                  outputs=list(self.port_outputs))

    def __str__(self):
        dom = f"discrete time, dt = {self.dt}" if self.discrete else "continuous time"
        return (f"Agent with {self.n_states} states ({dom}): port inputs "
                f"{list(self.port_inputs)}, port outputs {list(self.port_outputs)}, "
                f"exogenous inputs {list(self.exogenous_inputs)}, exogenous outputs "
                f"{list(self.exogenous_outputs)}")


def as_statespace(sys, name="agent"):
    if isinstance(sys, control.StateSpace):
        return sys
    if isinstance(sys, control.TransferFunction):
        return control.tf2ss(sys)
    if isinstance(sys, control.InputOutputSystem):
        raise ParameterTypeError(
            f"{name} is a {type(sys).__name__}: the group consensus theory (Lemma 2, "
            "the modes A - sigma B_w C_z) is linear, so an agent must be a "
            "control.StateSpace or control.TransferFunction; linearize it first "
            "(control.linearize(sys, xeq, ueq))")
    raise ParameterTypeError(
        f"{name} must be a control.StateSpace, control.TransferFunction or AgentPort, "
        f"got {type(sys).__name__}")


def _select(spec, labels, find, what, name):
    """Positions of the signals chosen by ``spec`` (None: all)."""
    count = len(labels)
    if spec is None:
        return list(range(count))
    items = [spec] if isinstance(spec, (str, int, np.integer)) else list(spec)
    if not items:
        raise ParameterError(f"{name} selects no {what} (an empty sequence)")
    pos = []
    for item in items:
        if isinstance(item, (bool, np.bool_)):
            raise ParameterError(f"{name} must name {what}s or give their indices, "
                                 f"got {item!r}")
        if isinstance(item, (int, np.integer)):
            if not 0 <= int(item) < count:
                raise ParameterError(f"{name}: {what} index {int(item)} is outside "
                                     f"range({count})")
            pos.append(int(item))
            continue
        if not isinstance(item, str):
            raise ParameterError(f"{name} must name {what}s (str) or give their "
                                 f"indices (int), got {item!r}")
        found = find(item)
        if not found:
            raise ParameterError(f"{name}: the agent has no {what} {item!r} (its "
                                 f"{what}s are {labels})")
        pos.extend(int(i) for i in found)
    if len(set(pos)) != len(pos):
        raise ParameterError(f"{name} selects a {what} twice: {spec!r}")
    return pos


def agent_port(sys, inputs=None, outputs=None):
    """The network port of a linear agent.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or AgentPort
        The agent, continuous or discrete time.
    inputs, outputs : str, int or sequence of them, optional
        The port inputs ``w`` and outputs ``z`` by name (a base name such as
        ``"w"`` selects ``w[0], w[1], ...``) or index; default all, as many of
        each.

    Returns
    -------
    AgentPort

    Raises
    ------
    ParameterTypeError, ParameterError, DimensionError
        A nonlinear system; an unknown or repeated signal; unequal port sizes.

    Examples
    --------
    >>> import control as ct
    >>> import gcons_control as gc
    >>> agent = ct.ss([[0, 1], [0, 0]], [[0, 0], [1, 1]], [[1, 0], [1, 0]], 0,
    ...               inputs=["w[0]", "d[0]"], outputs=["z[0]", "y[0]"])
    >>> port = gc.agent_port(agent, inputs="w", outputs="z")
    >>> port.exogenous_inputs, port.mode_matrix(2.0)[1]
    (('d[0]',), array([-2.,  0.]))

    See Also
    --------
    closed_loop, modal_stability, control.interconnect
    """
    if isinstance(sys, AgentPort):
        if inputs is None and outputs is None:
            return sys
        sys = sys.sys
    ss = as_statespace(sys)
    if ss.ninputs == 0 or ss.noutputs == 0:
        raise DimensionError(
            f"the agent has {ss.ninputs} inputs and {ss.noutputs} outputs; a network "
            "port needs at least one of each")
    ins = _select(inputs, ss.input_labels, ss.find_inputs, "input", "inputs")
    outs = _select(outputs, ss.output_labels, ss.find_outputs, "output", "outputs")
    if len(ins) != len(outs):
        raise DimensionError(
            f"the port needs as many inputs w as outputs z (w_l = delta sum_k w_lk "
            f"(z_k - z_l)); got {len(ins)} inputs {[ss.input_labels[i] for i in ins]} "
            f"and {len(outs)} outputs {[ss.output_labels[i] for i in outs]}"
            + ("" if inputs is not None or outputs is not None else
               "; choose the port: agent_port(sys, inputs=..., outputs=...) by signal "
               "name or index"))
    ex_in = [i for i in range(ss.ninputs) if i not in set(ins)]
    ex_out = [j for j in range(ss.noutputs) if j not in set(outs)]
    A = np.array(ss.A, dtype=float)
    B = np.array(ss.B, dtype=float).reshape(A.shape[0], ss.ninputs)
    C = np.array(ss.C, dtype=float).reshape(ss.noutputs, A.shape[0])
    D = np.array(ss.D, dtype=float).reshape(ss.noutputs, ss.ninputs)
    for M, what in ((A, "A"), (B, "B"), (C, "C"), (D, "D")):
        if not np.all(np.isfinite(M)):
            raise ParameterError(f"the agent's {what} matrix must be finite")
    blocks = dict(A=A, B_w=B[:, ins], C_z=C[outs], D_zw=D[np.ix_(outs, ins)],
                  B_d=B[:, ex_in], C_y=C[ex_out], D_yd=D[np.ix_(ex_out, ex_in)],
                  D_yw=D[np.ix_(ex_out, ins)], D_zd=D[np.ix_(outs, ex_in)])
    for M in blocks.values():
        M.setflags(write=False)
    return AgentPort(
        **blocks, dt=check_dt(ss.dt, "the agent's dt"),
        port_inputs=tuple(ss.input_labels[i] for i in ins),
        port_outputs=tuple(ss.output_labels[j] for j in outs),
        exogenous_inputs=tuple(ss.input_labels[i] for i in ex_in),
        exogenous_outputs=tuple(ss.output_labels[j] for j in ex_out), sys=ss)


def mode_system(port, sigma):
    """The mode of ``sigma = delta lambda`` as a `control.StateSpace` (port loop closed by ``sigma``).

    A complex ``sigma`` gives the real ``2n x 2n`` realization of the conjugate
    pair, with ``re_``/``im_`` signals.
    """
    sigma = complex(sigma)
    P = port.port_system()
    m = port.n_port
    ins, outs = list(port.port_inputs), list(port.port_outputs)
    if sigma.imag == 0:
        S = control.feedback(P, sigma.real * np.eye(m))
    else:
        I = np.eye(m)
        G = np.block([[sigma.real * I, -sigma.imag * I], [sigma.imag * I, sigma.real * I]])
        S = control.feedback(control.append(P, P), G)
        # the real and imaginary parts of the complex signals
        ins = [f"re_{v}" for v in ins] + [f"im_{v}" for v in ins]
        outs = [f"re_{v}" for v in outs] + [f"im_{v}" for v in outs]
    return control.StateSpace(S.A, S.B, S.C, S.D, S.dt, inputs=ins, outputs=outs)


def _paper_port(A, B, K, dt):
    """The AgentPort of the paper's protocol, ``ss(A, B, K, 0)``."""
    m, n = K.shape
    empty = {k: np.zeros(s) for k, s in (("B_d", (n, 0)), ("C_y", (0, n)),
                                         ("D_yd", (0, 0)), ("D_yw", (0, m)),
                                         ("D_zd", (m, 0)))}
    blocks = dict(A=A, B_w=B, C_z=K, D_zw=np.zeros((m, m)), **empty)
    for M in blocks.values():
        M.setflags(write=False)
    labels_u = tuple(f"u[{i}]" for i in range(m))
    labels_z = tuple(f"z[{i}]" for i in range(m))
    sys = control.StateSpace(A, B, K, np.zeros((m, m)), dt, inputs=list(labels_u),
                             outputs=list(labels_z))
    return AgentPort(**blocks, dt=dt, port_inputs=labels_u, port_outputs=labels_z,
                     exogenous_inputs=(), exogenous_outputs=(), sys=sys)


def _is_agent(x):
    return isinstance(x, (AgentPort, control.InputOutputSystem)) or \
        isinstance(getattr(x, "port", None), AgentPort)


def _has_output_map(sys):
    """True when a plant's outputs are not its state (``C != I`` or ``D != 0``)."""
    C, D = np.asarray(sys.C), np.asarray(sys.D)
    return C.shape != (sys.nstates, sys.nstates) or not np.array_equal(C, np.eye(sys.nstates)) \
        or bool(np.any(D))


def agent_arguments(args, rest, func, *, dt=None, strict_dtype=False, feedthrough=False,
                    optional=0):
    """Split a protocol function's positional arguments into ``(port, rest)``.

    ``rest`` names the remaining arguments (the last ``optional`` may be left
    out, returned as None).  Unless ``feedthrough``, a port with ``D_zw != 0``
    is refused.
    """
    args = tuple(args)
    k = len(rest)
    forms = (f"{func}(agent, {', '.join(rest)}) or {func}(A, B, K, {', '.join(rest)})"
             if rest else f"{func}(agent) or {func}(A, B, K)")
    first = args[0] if args else None
    counts = range(k + 1 - optional, k + 2)
    # (plant, None, K, ...): the plant's A and B with the gain K; the second
    # argument of the agent form is the network (or the rest), never None
    legacy = (isinstance(first, control.InputOutputSystem) and len(args) - 2 in counts
              and (args[1] is None or (k > 0 and not hasattr(args[1], "laplacian"))))
    if _is_agent(first) and not legacy:
        pad = (None,) * (k + 1 - len(args))
        if len(args) not in counts:
            tail = f", {', '.join(rest)}" if rest else ""
            raise ParameterTypeError(f"{func}() takes {forms}; got {len(args)} "
                                     "positional arguments with an agent first (a plant "
                                     f"with a gain K: {func}(plant, None, K{tail}))")
        port = agent_port(first if not isinstance(getattr(first, "port", None), AgentPort)
                          else first.port)
        if dt is not None and check_dt(dt) != port.dt:
            raise ParameterError(
                f"dt={dt!r} disagrees with the agent model's dt={port.sys.dt!r}; pass one")
        if not feedthrough and np.any(port.D_zw):
            raise ParameterError(
                "the agent's port has direct feedthrough D_zw != 0 (from its port inputs "
                f"{list(port.port_inputs)} to its port outputs {list(port.port_outputs)}): "
                "the network loop is then algebraic, w = -delta (L (x) I)(I + delta L (x) "
                "D_zw)^-1 (L (x) C_z) x, and the modes A - sigma B_w (I + sigma D_zw)^-1 "
                "C_z are not affine in sigma, which the exact sets and patterns rely on; "
                "choose a strictly proper port (D_zw = 0), e.g. by a filter on z")
        return port, args[1:] + pad
    if len(args) - 2 not in counts:
        raise ParameterTypeError(f"{func}() takes {forms}; got {len(args)} positional "
                                 "arguments")
    pad = (None,) * (k + 3 - len(args))
    A, B, K = args[:3]
    if legacy and isinstance(first, control.StateSpace) and _has_output_map(first):
        warn(
            f"{func}(plant, None, K, ...) couples the plant's full state by K (the paper's "
            "protocol (2)); the plant's C and D are not used. To couple through the "
            "plant's outputs, give the agent with its port: "
            f"{func}(gc.agent_port(agent, inputs=..., outputs=...), ...), or "
            "gc.observer_protocol for an observer-based protocol",
            GconsWarning)
    A, B, dt = check_agent(A, B, dt, strict_dtype=strict_dtype)
    A, B, K = check_system(A, B, K, strict_dtype=strict_dtype)
    return _paper_port(A, B, K, dt), args[3:] + pad
