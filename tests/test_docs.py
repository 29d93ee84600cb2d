"""The documentation site's sources, checked without running Sphinx.

The API reference is generated from the code (``docs/apigen.py``): every
public name must be documented exactly once, every page must be reachable,
every doctest on a page must run in the default test run, and the
tolerance tables must hold every row of ``_tolerances.TOLERANCES``.
"""

import ast
import importlib
import importlib.util
import pkgutil
import re
import tomllib
from pathlib import Path

import pytest

import gcons_control
from gcons_control._tolerances import TOLERANCES, tolerance_table

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
EXAMPLES = ROOT / "examples"


def _load(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def apigen():
    return _load(DOCS / "apigen.py", "gcons_docs_apigen")


@pytest.fixture(scope="module")
def api_dir(apigen, tmp_path_factory):
    out = tmp_path_factory.mktemp("api")
    apigen.write_api(out)
    return out


def _public_names():
    """(module, name) for every name of every public module's ``__all__``,
    found here by walking the package (not by the generator's walk)."""
    mods = [gcons_control]
    for info in pkgutil.walk_packages(gcons_control.__path__, "gcons_control."):
        if not any(p.startswith("_") for p in info.name.split(".")):
            mods.append(importlib.import_module(info.name))
    for mod in mods:
        for name in getattr(mod, "__all__", ()):
            yield mod.__name__, name


def _documented(api_dir):
    """(currentmodule, name) of every autosummary entry of the generated pages."""
    entries = []
    for page in sorted(api_dir.glob("*.rst")):
        current = None
        in_summary = False
        for line in page.read_text().splitlines():
            if line.startswith(".. currentmodule:: "):
                current = line.split("::", 1)[1].strip()
            elif line.startswith(".. autosummary::"):
                in_summary = True
            elif in_summary and line.startswith("   ") and not line.strip().startswith(":"):
                entries.append((current, line.strip()))
            elif in_summary and line and not line.startswith("   "):
                in_summary = False
    return entries


def test_every_public_name_is_documented_once(api_dir):
    entries = _documented(api_dir)
    assert len(entries) == len(set(entries))
    objects = {}
    for mod, name in entries:
        obj = getattr(importlib.import_module(mod), name)
        objects.setdefault((name, id(obj)), []).append(f"{mod}.{name}")
    twice = {k: v for k, v in objects.items() if len(v) > 1}
    assert not twice, twice
    missing = []
    for mod, name in _public_names():
        obj = getattr(importlib.import_module(mod), name)
        if (name, id(obj)) not in objects:
            missing.append(f"{mod}.{name}")
    assert not missing, missing


def test_top_level_names_are_documented_at_the_top(api_dir):
    # users write gc.simulate: that is the documented path
    entries = set(_documented(api_dir))
    assert {("gcons_control", n) for n in gcons_control.__all__} <= entries


def test_the_index_reaches_every_module_page(api_dir):
    index = (api_dir / "index.rst").read_text()
    toctree = index.split(".. toctree::", 1)[1].split("\n\n", 2)[1]
    listed = {line.strip() for line in toctree.splitlines()}
    pages = {p.stem for p in api_dir.glob("*.rst")} - {"index"}
    assert listed == pages
    public = {m for m, _ in _public_names()}
    assert public <= pages


def test_a_reexport_links_to_its_documented_home(api_dir):
    text = (api_dir / "gcons_control.protocol.rst").read_text()
    assert ":py:obj:`~gcons_control.simulate`" in text


def test_conventions_tables_hold_every_tolerance(apigen):
    keywords, fixed = apigen.tolerance_tables()
    assert keywords == tolerance_table()
    rows = keywords.splitlines()[2:] + fixed.splitlines()[2:]
    assert len(rows) == len(TOLERANCES)
    for t in TOLERANCES:
        assert sum(f"| {t.decision} |" in r for r in rows) >= 1, t.decision
    for t in TOLERANCES:
        if t.keyword.endswith("tol"):
            assert any(f"| `{t.keyword}` |" in r for r in keywords.splitlines()), t.keyword
    page = (DOCS / "conventions.md").read_text()
    assert "```{include} _generated/tolerance_keywords.md" in page
    assert "```{include} _generated/tolerance_fixed.md" in page
    assert "| decision | rule |" not in page        # no hand-made copy to drift


def test_every_page_with_a_doctest_runs_in_the_default_test_run():
    ini = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert "--doctest-glob=*.md" in ini["addopts"].split()
    doctested = {f"docs/{p.name}" for p in DOCS.glob("*.md") if ">>> " in p.read_text()}
    assert doctested, "the pages hold doctests"
    assert doctested <= set(ini["testpaths"])
    assert "README.md" in ini["testpaths"]


def _toctree_entries(text):
    blocks = re.findall(r"```\{toctree\}\n(.*?)```", text, flags=re.S)
    return {line.strip() for b in blocks for line in b.splitlines()
            if line.strip() and not line.strip().startswith(":")}


def test_every_page_is_in_a_toctree():
    listed = set()
    for page in DOCS.glob("*.md"):
        listed |= _toctree_entries(page.read_text())
    pages = {p.stem for p in DOCS.glob("*.md")} - {"index"}
    assert pages <= listed, pages - listed
    for entry in listed:
        assert (DOCS / f"{entry}.md").is_file() or entry in ("auto_examples/index",
                                                             "api/index"), entry


def test_pages_name_existing_figures_and_files():
    for page in DOCS.glob("*.md"):
        text = page.read_text()
        for target in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
            assert (DOCS / target).is_file(), (page.name, target)
        for target in re.findall(r"```\{(?:literalinclude|include)\} (\S+)", text):
            if not target.startswith("_generated/"):
                assert (DOCS / target).is_file(), (page.name, target)


def test_readme_links_exist():
    text = (ROOT / "README.md").read_text()
    links = re.findall(r"\]\(([^)#]+)\)", text)
    local = [t for t in links if "://" not in t]
    assert local
    for target in local:
        assert (ROOT / target).is_file(), target


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.py")), ids=lambda p: p.name)
def test_every_example_has_a_gallery_title(path):
    doc = ast.get_docstring(ast.parse(path.read_text()), clean=False)
    title, underline = doc.splitlines()[:2]
    assert title.strip() and set(underline) == {"="} and len(underline) >= len(title)


def test_gallery_header_exists():
    assert (EXAMPLES / "GALLERY_HEADER.rst").is_file()


def test_aliases_point_to_the_documented_page(apigen):
    aliases = apigen.aliases()
    assert aliases["gcons_control.protocol.simulation.simulate"] == "gcons_control.simulate"
    assert aliases["gcons_control.protocol.simulate"] == "gcons_control.simulate"
    assert (aliases["gcons_control.plotting.graphs.plot_network"]
            == "gcons_control.plotting.plot_network")
    assert "gcons_control.simulate" not in aliases        # the home is no alias
    # by the (private) module that defines it, as a docstring may name it
    assert (aliases["gcons_control.plotting._figure.ConsensusPlot"]
            == "gcons_control.plotting.ConsensusPlot")


def test_gallery_shows_the_figures_an_example_writes(tmp_path, monkeypatch):
    pytest.importorskip("sphinx_gallery")                 # the docs extra
    gs = _load(DOCS / "_ext" / "gallery_support.py", "gcons_docs_gallery_support")
    monkeypatch.setattr(gs, "OUTPUT", tmp_path / "out")
    src = str(EXAMPLES / "paper_example.py")
    argv = gs.example_argv({}, {"src_file": src})
    out = Path(argv[0])
    assert argv == [str(tmp_path / "out" / "paper_example")] and not any(out.iterdir())
    (out / "b.png").write_bytes(b"\x89PNG first")
    (out / "a.png").write_bytes(b"\x89PNG second")
    (out / "data.csv").write_text("not a figure")
    targets = [tmp_path / f"sphx_glr_paper_example_{i:03d}.png" for i in (1, 2, 3)]
    block_vars = {"src_file": src, "image_path_iterator": iter(targets)}
    rst = gs.written_figures(None, block_vars, {"src_dir": str(tmp_path)})
    assert targets[0].is_file() and targets[1].is_file() and not targets[2].exists()
    assert {targets[0].read_bytes(), targets[1].read_bytes()} == {b"\x89PNG first",
                                                                 b"\x89PNG second"}
    assert "sphx_glr_paper_example_001.png" in rst and "002" in rst
    # nothing new written: nothing shown twice
    again = gs.written_figures(None, {"src_file": src, "image_path_iterator": iter(targets[2:])},
                               {"src_dir": str(tmp_path)})
    assert again == "" and not targets[2].exists()
    # a new run starts from an empty folder
    assert gs.example_argv({}, {"src_file": src}) == argv and not any(out.iterdir())


def test_gallery_order_names_every_example():
    text = (DOCS / "_ext" / "gallery_support.py").read_text()
    order = ast.literal_eval(text.split("ORDER = ", 1)[1].split(")\n", 1)[0] + ")")
    assert sorted(order) == sorted(p.name for p in EXAMPLES.glob("*.py"))
