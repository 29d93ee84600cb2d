"""The one tolerance table (gcons_control._tolerances.TOLERANCES) against
the code and docs/architecture.md (the documentation's Conventions tables
are generated from it: tests/test_docs.py)."""

import importlib
import inspect
from pathlib import Path
import re

import pytest

import gcons_control as gc
from gcons_control import _tolerances
from gcons_control._tolerances import TOLERANCES

ROOT = Path(gc.__file__).parent.parent
KEYWORDS = {t.keyword for t in TOLERANCES if t.keyword.endswith("tol")}


def _is_tolerance_keyword(name):
    return name in ("tol", "rtol") or name.endswith("_tol")


def test_architecture_names_every_tolerance_keyword_and_no_other():
    text = (ROOT / "docs" / "architecture.md").read_text()
    named = {w for w in re.findall(r"`(\w+)`", text) if _is_tolerance_keyword(w)}
    assert named == KEYWORDS


@pytest.mark.parametrize("row", TOLERANCES, ids=lambda t: t.constant or t.decision)
def test_every_listed_default_is_the_codes(row):
    if not row.constant:
        assert row.default == "exact"
        return
    mod, _, name = row.constant.rpartition(".")
    module = importlib.import_module(f"gcons_control.{mod}") if mod else _tolerances
    assert getattr(module, name) == row.default


def _public_modules():
    import pkgutil

    yield gc
    for info in pkgutil.walk_packages(gc.__path__, "gcons_control."):
        if not any(part.startswith("_") for part in info.name.split(".")[1:]):
            yield importlib.import_module(info.name)


def _public_callables():
    """Every public function, class and public method of a public class, in
    every public module (signatures read by inspect)."""
    for mod in _public_modules():
        for name in getattr(mod, "__all__", ()):
            obj = getattr(mod, name)
            if callable(obj):
                yield f"{mod.__name__}.{name}", obj
            if inspect.isclass(obj):
                for attr, member in vars(obj).items():
                    if not attr.startswith("_") and callable(member):
                        yield f"{mod.__name__}.{name}.{attr}", member


def test_every_tolerance_keyword_of_the_api_is_in_the_table():
    seen = set()
    for name, obj in _public_callables():
        try:
            params = inspect.signature(obj).parameters
        except (TypeError, ValueError):
            continue
        for p in params:
            if _is_tolerance_keyword(p):
                assert p in KEYWORDS, (name, p)
                seen.add(p)
    assert seen == KEYWORDS
    # methods carry keywords too (net.zero_eigenvalue_count(zero_tol=...))
    methods = {n for n, _ in _public_callables() if n.count(".") >= 3}
    assert "gcons_control.graph.network.ClusteredNetwork.zero_eigenvalue_count" in methods


def test_every_tolerance_constant_of_the_package_is_in_the_table():
    listed = {t.constant for t in TOLERANCES}
    pattern = re.compile(r"^(_?[A-Z][A-Z0-9_]*(?:RTOL|_TOL|TOL_LARGE|SAFETY|COND_LIMIT|"
                         r"SEARCH_RANGE|SEARCH_FLOOR|COND_FACTOR))\s*=", re.M)
    for path in sorted((ROOT / "gcons_control").rglob("*.py")):
        rel = path.relative_to(ROOT / "gcons_control").with_suffix("")
        prefix = "" if rel.parts == ("_tolerances",) else ".".join(rel.parts) + "."
        for name in pattern.findall(path.read_text()):
            assert prefix + name in listed, f"{rel}: {name} is in no table"
