"""Progress bars for long work (private): one helper for every layer.

Every long call takes ``progress=True`` and reports through
:func:`progress_bar`: a :mod:`tqdm` bar on standard error shown once the work
has lasted :data:`DELAY` seconds.  A bar needs the call's ``progress`` and
that of every call it was made from (:func:`honours_progress`), and the
global mode (:func:`set_progress`, else ``GCONS_PROGRESS``): ``"auto"`` (a
terminal or notebook on standard error), ``"always"`` or ``"never"``.
"""

import contextlib
import contextvars
import functools
import inspect
import os
import sys

from ._validation import check_progress
from .exceptions import ParameterError

__all__ = ["set_progress", "get_progress"]

#: Seconds of work before a bar is shown.
DELAY = 2.0

#: Name of the environment variable read when no setting was made.
ENV_VAR = "GCONS_PROGRESS"

_MODES = ("auto", "always", "never")
_ALIASES = {"auto": "auto", "always": "always", "never": "never",
            "1": "always", "true": "always", "on": "always", "yes": "always",
            "0": "never", "false": "never", "off": "never", "no": "never"}
_setting = None          # set_progress's value; None: read ENV_VAR
_quiet = contextvars.ContextVar("gcons_control_quiet", default=False)


def _mode_of(value, name):
    if value is True:
        return "always"
    if value is False:
        return "never"
    if isinstance(value, str) and value.strip().lower() in _ALIASES:
        return _ALIASES[value.strip().lower()]
    raise ParameterError(f"{name} must be one of {_MODES} (or True / False), got {value!r}")


def set_progress(mode):
    """Set the global progress-bar switch of every long call.

    Parameters
    ----------
    mode : {"auto", "always", "never"} or bool or None
        ``"auto"`` (default): a bar only when standard error is a terminal
        or a notebook; ``"always"`` (True): also into files and pipes;
        ``"never"`` (False): no bar, whatever a call's ``progress=``.  None:
        back to ``GCONS_PROGRESS`` (same values), else ``"auto"``.

    Returns
    -------
    str
        The previous mode, so ``set_progress(old)`` restores it.

    Raises
    ------
    ParameterError
        ``mode`` is none of these.

    See Also
    --------
    get_progress

    Examples
    --------
    >>> import gcons_control as gc
    >>> old = gc.set_progress("never")
    >>> gc.get_progress()
    'never'
    >>> _ = gc.set_progress(old)
    """
    global _setting
    new = None if mode is None else _mode_of(mode, "mode")
    old = get_progress()
    _setting = new
    return old


def get_progress():
    """The global progress-bar mode: ``"auto"``, ``"always"`` or ``"never"``.

    Returns
    -------
    str
        :func:`set_progress`'s value, else the environment variable
        ``GCONS_PROGRESS``, else ``"auto"``.

    Raises
    ------
    ParameterError
        ``GCONS_PROGRESS`` holds none of the accepted values.

    See Also
    --------
    set_progress

    Examples
    --------
    >>> import gcons_control as gc
    >>> gc.get_progress() in ("auto", "always", "never")
    True
    """
    if _setting is not None:
        return _setting
    env = os.environ.get(ENV_VAR)
    if env is None or not env.strip():
        return "auto"
    return _mode_of(env, f"the environment variable {ENV_VAR}")


def _interactive_stderr():
    err = sys.stderr
    if err is None:
        return False
    try:
        if err.isatty():
            return True
    except (AttributeError, ValueError):
        return False
    # a Jupyter kernel's stderr is not a terminal, but tqdm.auto draws a widget there
    return type(err).__module__.startswith("ipykernel")


def bars_allowed():
    """True if a bar may be drawn now (global mode, outer calls, terminal)."""
    if _quiet.get():
        return False
    mode = get_progress()
    if mode == "never":
        return False
    return mode == "always" or _interactive_stderr()


@contextlib.contextmanager
def quiet(enabled=True):
    """Within the block, no bar is drawn (if ``enabled``)."""
    if not enabled:
        yield
        return
    token = _quiet.set(True)
    try:
        yield
    finally:
        _quiet.reset(token)


def honours_progress(func):
    """Decorate a public call that takes ``progress``: with ``progress=False``
    nothing it calls draws a bar."""
    sig = inspect.signature(func)
    default = sig.parameters["progress"].default

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        progress = kwargs.get("progress", default)
        if "progress" not in kwargs and len(args) > list(sig.parameters).index("progress"):
            progress = sig.bind(*args, **kwargs).arguments.get("progress", default)
        with quiet(progress is False):
            return func(*args, **kwargs)

    return wrapper


@contextlib.contextmanager
def progress_bar(total=None, *, desc, unit="it", enabled=True):
    """A bar (context manager) with ``update(k)`` and ``set_postfix_str(s)``
    of ``total`` steps (None: open-ended) named ``unit``, doing ``desc``; drawn
    if ``enabled`` and :func:`bars_allowed`."""
    bar = NoBar()
    if check_progress(enabled) and bars_allowed():
        try:
            from tqdm.auto import tqdm
        except ImportError:  # pragma: no cover - tqdm is a dependency
            tqdm = None
        if tqdm is not None:
            # tqdm prints f"{rate:.2f}{unit}/s": "212.00 points/s" needs the space
            bar = tqdm(total=total, desc=desc, unit=" " + unit.lstrip(" "), delay=DELAY,
                       leave=False, dynamic_ncols=True, file=sys.stderr)
    try:
        yield bar
    finally:
        bar.close()


class NoBar:
    """The bar when progress is off (or tqdm is missing)."""

    n = 0

    def update(self, k=1):
        self.n += k

    def set_postfix_str(self, s, refresh=True):
        pass

    def set_description_str(self, s, refresh=True):
        pass

    def close(self):
        pass
