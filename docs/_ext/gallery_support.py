"""sphinx-gallery hooks for the scripts of ``examples/``.

The examples are ordinary scripts: each takes an output folder on the
command line, writes its figures there with ``savefig`` and closes them.
The gallery runs them as they are: :func:`example_argv` gives each run a
fresh folder under ``docs/_build/gallery_output/``, and
:func:`written_figures` (an image scraper) shows every PNG the script wrote
there, in the order written.  :class:`ExampleOrder` puts the paper's example
first.
"""

import shutil
from pathlib import Path

from sphinx_gallery.scrapers import figure_rst

OUTPUT = Path(__file__).resolve().parents[1] / "_build" / "gallery_output"

#: reading order of the gallery; scripts not listed follow alphabetically
ORDER = ("paper_example.py", "custom_network.py", "compose_control.py",
         "output_feedback.py", "discrete_time.py", "beyond_the_paper.py",
         "equitable_refinement.py")

_shown = {}


def _outdir(src_file):
    return OUTPUT / Path(src_file).stem


def example_argv(gallery_conf, script_vars):
    """The command-line arguments of one example: its own empty output folder."""
    out = _outdir(script_vars["src_file"])
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    _shown[out] = set()
    return [str(out)]


def written_figures(block, block_vars, gallery_conf):
    """Image scraper: the PNG files the example wrote since the last block."""
    out = _outdir(block_vars["src_file"])
    seen = _shown.setdefault(out, set())
    new = sorted((p for p in out.glob("**/*.png") if p not in seen),
                 key=lambda p: (p.stat().st_mtime_ns, p.name))
    images = []
    for path, target in zip(new, block_vars["image_path_iterator"]):
        shutil.copyfile(path, target)
        seen.add(path)
        images.append(target)
    return figure_rst(images, gallery_conf["src_dir"])


class ExampleOrder:
    """``within_subsection_order``: :data:`ORDER` first, then by file name."""

    def __init__(self, src_dir):
        self.src_dir = src_dir

    def __call__(self, filename):
        return (ORDER.index(filename) if filename in ORDER else len(ORDER), filename)

    def __repr__(self):
        return f"<{type(self).__name__}>"
