"""Progress bars for long work (private): one helper for every layer.

Every call that can run longer than a few seconds at 10^4-10^6 agents takes
``progress=True`` (the default) and reports through :func:`progress_bar`:
a :mod:`tqdm` bar on standard error that appears only once the work has
lasted :data:`DELAY` seconds (so small problems print nothing), with the
rate and an estimate of the time left when the total is known.
``progress=False`` keeps it quiet.  tqdm is a dependency of the package;
if it cannot be imported the bar is silently a no-op.
"""

import contextlib

from ._validation import check_progress

__all__ = []

#: Seconds of work before a bar is shown.
DELAY = 2.0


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


@contextlib.contextmanager
def progress_bar(total=None, *, desc, unit="it", enabled=True):
    """A progress bar (context manager) with ``update(k)`` and
    ``set_postfix_str(s)``.

    Parameters
    ----------
    total : int, optional
        Number of steps (then tqdm shows the time left); None for an
        open-ended count (e.g. ARPACK matrix-vector products).
    desc : str
        What is being done, in the user's words ("eigenvalues of L-hat").
    unit : str
        Name of one step.
    enabled : bool
        False: no output at all.
    """
    bar = NoBar()
    if check_progress(enabled):
        try:
            from tqdm.auto import tqdm
        except ImportError:  # pragma: no cover - tqdm is a dependency
            tqdm = None
        if tqdm is not None:
            bar = tqdm(total=total, desc=desc, unit=unit, delay=DELAY, leave=False,
                       dynamic_ncols=True)
    try:
        yield bar
    finally:
        bar.close()
