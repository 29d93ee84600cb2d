r"""The root locus of an agent's port loop and the network's real modes on it.

For a real eigenvalue ``lambda`` of L-hat the mode ``A - delta lambda B_w
C_z`` is the port loop ``P = (A, B_w, C_z, 0)`` closed by the negative
feedback gain ``k = delta lambda``: its poles move along the root locus of
``P`` (`control.root_locus_map`).  The admissible ``delta`` of that mode are
the gains ``k`` where the locus stays in the open left half-plane (inside the
unit circle for ``dt > 0``), divided by ``lambda``.

* :func:`port_root_locus` -- the computation (a :class:`PortRootLocus`);
* its ``.plot()`` draws it by
  :func:`gcons_control.plotting.plot_port_root_locus`.
"""

import math
from dataclasses import dataclass, field

import numpy as np

import control

from .._results import Result
from .._validation import check_delta, check_network, is_discrete
from ..exceptions import DimensionError
from ..graph.spectral import eigenvalues
from .admissible import CouplingIntervals, mode_coupling_set
from .agent import agent_arguments

__all__ = ["port_root_locus", "PortRootLocus"]


@dataclass(frozen=True, eq=False, repr=False)
class PortRootLocus(Result):
    """The root locus of the port loop and the network's real modes on it.

    Attributes
    ----------
    locus : control.PoleZeroData
        `control.root_locus_map` of the port loop: ``locus.loci[i]`` the
        closed-loop poles at gain ``locus.gains[i]``.
    stable_gains : CouplingIntervals
        The gains ``k > 0`` with ``A - k B_w C_z`` certified Hurwitz (Schur
        for ``dt > 0``): :func:`gcons_control.mode_coupling_set` with
        ``lambda = 1``.
    eigenvalues : ndarray of float
        The real nonzero eigenvalues of L-hat (empty without a network).
    mode_sets : tuple of CouplingIntervals
        For each of them, the admissible ``delta``: ``stable_gains /
        lambda``.
    real_set : CouplingIntervals
        Their intersection: the admissible ``delta`` of the real modes
        (complex modes of L-hat leave the locus and are not included).
    delta : float or None
        The coupling strength whose gains ``delta lambda`` are marked.
    marked_poles : tuple of ndarray
        The poles of ``A - delta lambda B_w C_z`` for each real ``lambda``.
    n_complex : int
        Number of complex eigenvalues of L-hat (off the locus).
    dt : 0, True or float
    uncertain : CouplingIntervals
        Gains that double precision cannot decide in the agent's realization
        (``mode_coupling_set``'s ``.uncertain``); in none of the sets above
        (the undecided ``delta`` of a mode are ``uncertain / lambda``).
    """

    locus: object
    stable_gains: CouplingIntervals
    eigenvalues: np.ndarray
    mode_sets: tuple
    real_set: CouplingIntervals
    delta: object
    marked_poles: tuple
    n_complex: int
    dt: object = 0
    uncertain: CouplingIntervals = field(default_factory=CouplingIntervals)

    _dict_omit = ("locus",)
    _repr_fields = ("stable_gains", "real_set", "delta")

    @property
    def discrete(self):
        """True for a discrete-time agent."""
        return is_discrete(self.dt)

    def plot(self, ax=None, **kwargs):
        """Draw it; see :func:`gcons_control.plotting.plot_port_root_locus`."""
        from ..plotting import plot_port_root_locus

        return plot_port_root_locus(self, ax=ax, **kwargs)

    def __str__(self):
        lines = [f"Root locus of the port loop: stable for gains k in {self.stable_gains}"
                 + (f" (undecided in double precision: {self.uncertain})"
                    if self.uncertain else "")]
        for lam, s in zip(self.eigenvalues, self.mode_sets):
            lines.append(f"  lambda = {lam:.6g}: delta in {s}")
        if self.eigenvalues.size:
            lines.append(f"real modes together: delta in {self.real_set}"
                         + (f" ({self.n_complex} complex eigenvalue(s) of L-hat off the "
                            "locus)" if self.n_complex else ""))
        return "\n".join(lines)


def _scaled(intervals, lam):
    return CouplingIntervals(tuple((lo / lam, hi / lam) for lo, hi in intervals))


def port_root_locus(*args, net=None, delta=None, gains=None, dt=None):
    r"""Root locus of the port loop, with the admissible delta of each real mode.

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent with a single-signal port (`control.root_locus_map` is
        SISO); or the paper's arrays ``A, B, K`` (three positional
        arguments) with ``B`` one column.
    net : ClusteredNetwork, optional
        Its real nonzero eigenvalues of L-hat are placed on the locus.
    delta : float, optional
        Marks the poles at the gains ``delta lambda``.
    gains : array_like, optional
        Gains of the locus (python-control's choice if None).
    dt : None, 0 or float, optional
        As in :func:`gcons_control.modal_stability`.

    Returns
    -------
    PortRootLocus

    Raises
    ------
    DimensionError
        If the port has more than one signal.
    ParameterError, ParameterTypeError, NotEquitableError
        As :func:`gcons_control.modal_stability`.

    Warns
    -----
    PrecisionWarning
        When some gains are undecided in double precision (``.uncertain``).

    See Also
    --------
    control.root_locus_map, mode_coupling_set, admissible_coupling,
    gcons_control.plotting.plot_port_root_locus

    Notes
    -----
    In the paper: Theorem 1 and Lemma 2.

    Examples
    --------
    The paper's oscillator with a gain that is not the Riccati one:
    ``A - k BK`` is Hurwitz for ``k`` in ``(0, 2)`` only.

    >>> import gcons_control as gc
    >>> A, B = gc.harmonic_oscillator()
    >>> rl = gc.port_root_locus(A, B, [[-0.5, 1.0]], net=gc.paper_network(), delta=0.5)
    >>> print(rl.stable_gains)
    (0, 2)
    >>> print(rl.real_set)       # 2 / max lambda(L-hat) = 2 / 2.1099
    (0, 0.947911)
    """
    port, _ = agent_arguments(args, (), "port_root_locus", dt=dt)
    if port.n_port != 1:
        raise DimensionError(
            f"port_root_locus needs a single-signal port (control.root_locus_map is "
            f"SISO); this port has {port.n_port} signals; use "
            "gcons_control.consensus_region for the sigma plane of a MIMO port")
    if delta is not None:
        delta = check_delta(delta)
    lam = np.zeros(0)
    n_complex = 0
    if net is not None:
        check_network(net)
        ev = np.asarray(eigenvalues(net, "reduced", nonzero=True), dtype=complex)
        real = ev.imag == 0
        lam = np.sort(ev[real].real)
        n_complex = int((~real).sum())
    P = port.port_system()
    locus = (control.root_locus_map(P) if gains is None
             else control.root_locus_map(P, gains=np.asarray(gains, dtype=float)))
    unit = mode_coupling_set(port, 1.0)
    mode_sets = tuple(_scaled(unit.intervals, x) for x in lam)
    real_set = CouplingIntervals(((0.0, math.inf),))
    for s in mode_sets:
        real_set = real_set.intersection(s)
    marked = tuple(np.linalg.eigvals(port.mode_matrix(delta * x)) for x in lam) \
        if delta is not None else ()
    lam.setflags(write=False)
    return PortRootLocus(locus=locus, stable_gains=unit.set, eigenvalues=lam,
                         mode_sets=mode_sets, real_set=real_set, delta=delta,
                         marked_poles=marked, n_complex=n_complex, dt=port.dt,
                         uncertain=unit.uncertain)
