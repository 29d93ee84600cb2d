"""What every result object shares (private): its text, its JSON, its repr.

:func:`to_json` is the one encoding of the package's JSON:

=====================  =====================================================
Python value           JSON data
=====================  =====================================================
finite float           the number
``inf`` / ``-inf``     the strings ``"inf"`` / ``"-inf"`` (an unbounded
                       interval, a bound that no coupling strength meets)
``nan``                ``null`` (not defined, not computed)
complex ``z``          ``[re, im]`` (each part as a float); ``null`` if nan
numpy scalar / array   the Python number / nested lists
tuple, list            list;  dict: dict with ``str`` keys
a result               its ``to_dict()``
=====================  =====================================================

so ``json.dumps(result.to_dict(), allow_nan=False)`` always succeeds.
"""

import cmath
import dataclasses
import html
import math
import numbers
import sys
import weakref

import numpy as np
import scipy.sparse as sp

__all__ = []

#: Longest ``str`` table shown whole by ``_repr_html_``.
HTML_MAX_LINES = 60


def json_number(x):
    """A float as JSON data: the number, ``"inf"`` / ``"-inf"``, or None for nan."""
    x = float(x)
    if math.isfinite(x):
        return x
    if math.isnan(x):
        return None
    return "inf" if x > 0 else "-inf"


def to_json(x):
    """Plain JSON data of ``x`` by the package's one encoding (the table above)."""
    if x is None or isinstance(x, str):
        return x
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (numbers.Integral, np.integer)):
        return int(x)
    if isinstance(x, (numbers.Real, np.floating)):
        return json_number(x)
    if isinstance(x, (numbers.Complex, np.complexfloating)):
        z = complex(x)
        return None if cmath.isnan(z) else [json_number(z.real), json_number(z.imag)]
    if isinstance(x, np.ndarray):
        return to_json(x.tolist()) if x.dtype != object else [to_json(v) for v in x]
    if isinstance(x, dict):
        return {str(k): to_json(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_json(v) for v in x]
    if hasattr(x, "to_dict"):
        return x.to_dict()
    return str(x)                  # a hashable name (node, cluster) of another type


class Result:
    """Base of every result dataclass: ``to_dict``, ``repr`` and rich display.

    Class attributes a result sets: ``_dict_omit`` (fields left out of
    ``to_dict``), ``_dict_add`` (properties appended to it), ``_repr_fields``
    (the fields its ``repr`` shows; the first three fields by default).
    ``_to_dict(d)`` may convert entries of the field dictionary ``d``
    (still Python values; :func:`to_json` encodes the result).
    """

    __slots__ = ()
    _dict_omit = ()
    _dict_add = ()
    _repr_fields = None

    def _to_dict(self, d):
        return d

    def to_dict(self):
        """Plain JSON-safe data of the result's fields (:func:`to_json`)."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
             if f.name not in self._dict_omit}
        d.update((name, getattr(self, name)) for name in self._dict_add)
        return to_json(self._to_dict(d))

    def __repr__(self):
        names = self._repr_fields
        if names is None:
            names = [f.name for f in dataclasses.fields(self)][:3]
        parts = []
        for name in names:
            v = getattr(self, name)
            if isinstance(v, np.ndarray):
                text = f"<{v.dtype} array {'x'.join(map(str, v.shape))}>"
            else:
                text = repr(v)
                if len(text) > 60:
                    text = text[:57] + "..."
            parts.append(f"{name}={text}")
        return f"{type(self).__name__}({', '.join(parts)})"

    def _repr_pretty_(self, p, cycle):
        p.text(repr(self) if cycle else str(self))

    def _repr_html_(self):
        lines = str(self).splitlines()
        if len(lines) > HTML_MAX_LINES:
            cut = len(lines) - HTML_MAX_LINES
            lines = lines[:HTML_MAX_LINES] + [f"... ({cut} more lines: str(result))"]
        return f"<pre>{html.escape(chr(10).join(lines))}</pre>"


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


def readonly(*arrays):
    """Mark a result's own fresh ndarrays read-only (cached arrays handed out
    again: :func:`read_only`)."""
    for a in arrays:
        a.setflags(write=False)


# The buffers of sealed arrays, by id (weak: they go with their arrays): a
# result is sealed when its data is a read-only memoryview of one of them.
_SEALED = weakref.WeakValueDictionary()


def seal(buf):
    """``buf``, an array nothing else holds (a fresh result), made read-only
    without a copy: its data seen through a read-only memoryview, so that
    neither the result nor its ``.base`` can be made writeable again.  (The
    owner behind the memoryview, ``.base.obj``, can: only a caller who goes
    looking for it defeats the seal, as with any numpy array.)"""
    if _is_locked(buf):
        return buf
    if _sole_view(buf):
        # scipy's constructors hand out whole views of fresh buffers: seal the
        # buffer itself, which only this view can reach
        buf.setflags(write=False)
        buf = buf.base
    elif not (buf.flags.owndata and buf.flags.c_contiguous):
        buf = np.array(buf, order="C")
    buf.setflags(write=False)
    _SEALED[id(buf)] = buf
    out = np.frombuffer(memoryview(buf), dtype=buf.dtype)
    return out if buf.ndim == 1 else out.reshape(buf.shape)


def _sole_view(buf):
    """Whether ``buf`` views the whole of an ndarray that nothing else holds."""
    base = buf.base
    if not (isinstance(base, np.ndarray) and base.flags.owndata and base.flags.c_contiguous
            and buf.flags.c_contiguous and buf.dtype == base.dtype
            and buf.shape == base.shape
            and buf.__array_interface__["data"][0] == base.__array_interface__["data"][0]):
        return False
    del base
    return _ONE_HOLDER is not None and sys.getrefcount(buf.base) == _ONE_HOLDER


def _one_holder():
    """What ``sys.getrefcount`` says of a buffer one view holds (None without it:
    every view is then copied)."""
    if not hasattr(sys, "getrefcount"):
        return None
    view = np.zeros(1).view()
    return sys.getrefcount(view.base)


_ONE_HOLDER = _one_holder()


def _is_locked(buf):
    if buf.flags.writeable:
        return False
    top = owner(buf)
    return isinstance(top, bytes) or (isinstance(top, memoryview) and top.readonly
                                      and _SEALED.get(id(top.obj)) is top.obj)


def owner(buf):
    while isinstance(buf, np.ndarray) and buf.base is not None:
        buf = buf.base
    return buf


def read_only(a):
    """``a``, a fresh result (a sparse array's buffers in place, an ndarray),
    sealed read-only without a copy (:func:`seal`)."""
    if sp.issparse(a):
        a.data, a.indices, a.indptr = seal(a.data), seal(a.indices), seal(a.indptr)
        return a
    return seal(a)
