"""What every result object shares (private): text and JSON of its numbers.

:func:`fmt` and :func:`fmt_complex` write numbers in the ``__str__`` tables;
:func:`json_float` and :func:`json_complex` encode them for ``to_dict``;
:func:`readonly` freezes a result's arrays.
"""

import math

__all__ = []


def fmt(x):
    """Short text of a float (``inf``, ``0``, 6 significant digits)."""
    if x == math.inf:
        return "inf"
    if x == 0:
        return "0"
    return f"{x:.6g}"


def fmt_complex(z):
    """Short text of a complex number (real numbers without ``+0j``)."""
    z = complex(z)
    if z.imag == 0:
        return fmt(z.real)
    sign = "+" if z.imag > 0 else "-"
    return f"{z.real:.6g}{sign}{abs(z.imag):.6g}j"


def json_float(x):
    """A finite float, or None (JSON has no inf or nan)."""
    x = float(x)
    return x if math.isfinite(x) else None


def json_complex(z):
    """``[re, im]``."""
    z = complex(z)
    return [z.real, z.imag]


def readonly(*arrays):
    """Mark ndarrays read-only (results are immutable)."""
    for a in arrays:
        a.setflags(write=False)
