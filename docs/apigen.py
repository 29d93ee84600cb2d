"""Generate the API reference pages and the tolerance tables of the site.

Run by ``docs/conf.py`` before Sphinx reads the sources (and by
``tests/test_docs.py`` without Sphinx).  Nothing here lists a public name by
hand: the pages are written from the ``__all__`` of ``gcons_control`` and of
every public module beneath it, so a name added to an ``__all__`` appears in
the reference by itself, and so does a new public module.

Each object is documented once, under the shortest public path that exports
it (``gcons_control.simulate``, not ``gcons_control.protocol.simulation.simulate``);
a module page lists the names it re-exports from higher up as links.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from pathlib import Path

PACKAGE = "gcons_control"


def public_modules(package=PACKAGE):
    """Names of the package and every public module beneath it, top first.

    A module is public when no component of its dotted name starts with an
    underscore (``gcons_control.protocol._signals`` is private, so is
    ``__main__``) and it defines ``__all__``.
    """
    top = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(top.__path__, package + "."):
        if any(part.startswith("_") for part in info.name.split(".")):
            continue
        names.append(info.name)
    mods = []
    for name in names:
        mod = importlib.import_module(name)
        if getattr(mod, "__all__", None) is not None:
            mods.append(name)
    # parents before children, siblings alphabetically: the reading order
    return sorted(mods, key=lambda n: (n != package, n.split(".")))


def _summary(mod):
    doc = inspect.getdoc(mod) or ""
    return doc.strip().split("\n\n", 1)[0].replace("\n", " ")


def _key(name, obj):
    # a re-export is the same object under the same name; two constants that
    # happen to share a value (0, "C") are different names
    return name, id(obj)


def _kind(obj):
    if inspect.isclass(obj):
        return "class"
    if callable(obj):
        return "function"
    return "data"


def api_entries(package=PACKAGE):
    """What the reference documents: ``{module: [(name, home), ...]}``.

    ``home`` is the full dotted name under which the object is documented:
    ``module + "." + name`` for a name first exported by ``module``, or the
    higher module's path for a re-export.
    """
    entries = {}
    homes = {}
    for modname in public_modules(package):
        mod = importlib.import_module(modname)
        rows = []
        for name in mod.__all__:
            obj = getattr(mod, name)
            key = _key(name, obj)
            home = homes.setdefault(key, f"{modname}.{name}")
            rows.append((name, home))
        entries[modname] = rows
    return entries


def _title(text, char="="):
    return f"{text}\n{char * len(text)}\n"


def _autosummary(modname, names):
    lines = [f".. currentmodule:: {modname}", "", ".. autosummary::",
             "   :toctree: generated", "   :nosignatures:", ""]
    lines += [f"   {n}" for n in names]
    return "\n".join(lines) + "\n"


def _group_by_origin(modname, rows, modules):
    """Split a package's own names by the public module that defines them."""
    groups = {}
    for name, home in rows:
        obj = getattr(importlib.import_module(modname), name)
        origin = getattr(obj, "__module__", None) or modname
        # the nearest public ancestor module listed in the reference
        parts = origin.split(".")
        while parts and ".".join(parts) not in modules:
            parts.pop()
        origin = ".".join(parts) or modname
        # group by the subpackage directly below modname
        depth = modname.count(".") + 2
        section = ".".join(origin.split(".")[:depth]) if origin != modname else modname
        groups.setdefault(section, []).append(name)
    return groups


def module_page(modname, rows, modules):
    """The reST page of one module: its docstring, its own names, its re-exports."""
    own = [n for n, home in rows if home == f"{modname}.{n}"]
    again = [home for n, home in rows if home != f"{modname}.{n}"]
    out = [_title(modname), f".. automodule:: {modname}", "   :no-members:", ""]
    groups = _group_by_origin(modname, [(n, f"{modname}.{n}") for n in own], modules)
    if len(groups) > 1:
        for section, names in groups.items():
            summary = _summary(importlib.import_module(section))
            heading = section if section != modname else "Shared"
            out += [_title(heading, "-"), summary, "", _autosummary(modname, names)]
    elif own:
        out += [_autosummary(modname, own)]
    if again:
        links = ", ".join(f":py:obj:`~{home}`" for home in again)
        out += ["", _title("Also exported here", "-"),
                f"Documented under the module that exports them first: {links}.", ""]
    return "\n".join(out)


def index_page(modules):
    out = [_title("API reference"),
           "Every public name of :mod:`gcons_control` and of its subpackages, generated "
           "from their ``__all__``.  Most users need only ``import gcons_control as gc``: "
           "the first page lists what that namespace holds, grouped by subpackage; the "
           "other pages hold what only a subpackage or module exports (the figures of "
           ":mod:`gcons_control.plotting`, the paper's constants, the graph algorithms).",
           "", ".. toctree::", "   :maxdepth: 1", "   :hidden:", ""]
    out += [f"   {m}" for m in modules]
    out += ["", ".. list-table::", "   :header-rows: 1", "   :widths: 30 70", "",
            "   * - module", "     - what it holds"]
    for m in modules:
        out += [f"   * - :doc:`{m}`", f"     - {_summary(importlib.import_module(m))}"]
    return "\n".join(out) + "\n"


def write_api(outdir, package=PACKAGE):
    """Write ``index.rst`` and one page per public module into ``outdir``.

    Returns the list of files written.  Stale pages of modules that no
    longer exist are removed (the ``generated/`` stubs are autosummary's).
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    entries = api_entries(package)
    modules = list(entries)
    written = [outdir / "index.rst"]
    _write(written[0], index_page(modules))
    for modname, rows in entries.items():
        path = outdir / f"{modname}.rst"
        _write(path, module_page(modname, rows, modules))
        written.append(path)
    for old in outdir.glob("*.rst"):
        if old not in written:
            old.unlink()
    return written


def _write(path, text):
    # leave an unchanged file untouched, so Sphinx does not re-read it
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)


def tolerance_tables():
    """The *Conventions* page's tables, Markdown, from ``_tolerances.TOLERANCES``.

    The first is :func:`gcons_control._tolerances.tolerance_table` (every
    tolerance keyword); the second lists the fixed rules and the automatic
    routes' thresholds, which no keyword overrides.
    """
    from gcons_control._tolerances import TOLERANCES, _text, tolerance_table

    fixed = ["| decision | rule | constant | value | chosen by |", "|---|---|---|---|---|"]
    for t in TOLERANCES:
        if t.keyword.endswith("tol") or not t.constant:
            continue
        by = f"`{t.keyword}=`" if t.keyword else "--"
        fixed.append(f"| {t.decision} | {t.rule} | `{t.constant}` | `{_text(t.default)}` "
                     f"| {by} |")
    return tolerance_table(), "\n".join(fixed) + "\n"


def write_tolerances(outdir):
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    keywords, fixed = tolerance_tables()
    paths = [outdir / "tolerance_keywords.md", outdir / "tolerance_fixed.md"]
    _write(paths[0], keywords)
    _write(paths[1], fixed)
    return paths


def aliases(package=PACKAGE):
    """``{other dotted path: documented path}`` for every documented object.

    A docstring may name an object by the module that defines it
    (``gcons_control.protocol.simulation.simulate``) or by any module that
    re-exports it; the reference documents it once.  ``conf.py`` resolves
    such cross-references to the documented page with this map.
    """
    out = {}
    for modname, rows in api_entries(package).items():
        mod = importlib.import_module(modname)
        for name, home in rows:
            obj = getattr(mod, name)
            paths = {f"{modname}.{name}"}
            qual = getattr(obj, "__qualname__", None)
            if inspect.isclass(obj) or inspect.isfunction(obj):
                paths.add(f"{obj.__module__}.{qual}")
            for path in paths - {home}:
                out.setdefault(path, home)
    return out
