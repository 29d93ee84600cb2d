"""Every result object: JSON by the package's one encoding, a short repr,
IPython and HTML display."""

import dataclasses
import json
import math

import numpy as np
import pytest

import gcons_control as gc
from gcons_control._results import Result, to_json
from gcons_control.graph.final_states import reaches
from gcons_control.paper import PaperComparison
from gcons_control.protocol.admissible import CouplingIntervals

K_PAPER = np.array([[0.41421356, 1.35219345]])


def _results():
    net = gc.paper_network()
    A, B = gc.harmonic_oscillator()
    K = K_PAPER
    adm = gc.admissible_coupling(A, B, K, net, progress=False)
    x = np.random.default_rng(0).normal(size=(net.n_agents, 2))
    Ad = np.array([[1.0, 0.1], [-0.1, 1.0]])
    row = {"key": "K", "quantity": "K", "published": "[0.4142, 1.3522]",
           "computed": "[0.4142, 1.3522]", "match": True, "values": [0.41, 1.35]}
    return {
        "GroupConsensusReport": gc.analyze(net, progress=False),
        "Reaches": reaches(net),
        "CouplingBounds": gc.coupling_bounds(net),
        "CouplingBounds (discrete)": gc.coupling_bounds(Ad, B, net, dt=0.1),
        "ConsensusGroups": gc.consensus_groups(x, net),
        "ModalStability": gc.modal_stability(A, B, K, net, 2.0),
        "AsymptoticPattern": gc.asymptotic_pattern(A, B, K, net, 2.0),
        "PatternSweep": gc.pattern_vs_coupling(A, B, K, net, [0.5, 2.0], progress=False),
        "AdmissibleCoupling": adm,
        "AdmissibleSet": adm.group,
        "ModeCouplingSet": adm.group.modes[0],
        "CouplingIntervals": adm.group.set,
        "ConsensusRegion": gc.consensus_region(A, B, K, n=(21, 15)),
        "PaperComparison": PaperComparison([row], [], 0, 40.0, 300.0),
    }


@pytest.fixture(scope="module")
def results():
    return _results()


NAMES = [
    "GroupConsensusReport", "Reaches", "CouplingBounds", "CouplingBounds (discrete)",
    "ConsensusGroups", "ModalStability", "AsymptoticPattern", "PatternSweep",
    "AdmissibleCoupling", "AdmissibleSet", "ModeCouplingSet", "CouplingIntervals",
    "ConsensusRegion", "PaperComparison"]


@pytest.mark.parametrize("name", NAMES)
def test_result_round_trips_through_strict_json(results, name):
    r = results[name]
    assert isinstance(r, Result) and dataclasses.is_dataclass(r)
    d = r.to_dict()
    text = json.dumps(d, allow_nan=False)       # no NaN / Infinity tokens
    assert json.loads(text) == d


@pytest.mark.parametrize("name", NAMES)
def test_repr_is_short_and_names_the_class(results, name):
    r = results[name]
    text = repr(r)
    assert text.startswith(type(r).__name__ + "(") and len(text) < 300, text


@pytest.mark.parametrize("name", NAMES)
def test_rich_display_shows_the_table(results, name):
    r = results[name]
    html = r._repr_html_()
    assert html.startswith("<pre>") and html.endswith("</pre>")
    first = str(r).splitlines()[0]
    assert first.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;") in html

    class Printer:
        def __init__(self):
            self.out = []

        def text(self, s):
            self.out.append(s)

    p = Printer()
    r._repr_pretty_(p, False)
    assert p.out == [str(r)]
    p = Printer()
    r._repr_pretty_(p, True)
    assert p.out == [repr(r)]


def test_large_tables_are_cut_in_html():
    from gcons_control._results import HTML_MAX_LINES

    n = 2 * HTML_MAX_LINES                    # clusters of two agents, apart
    labels = np.arange(n) // 2
    net = gc.ClusteredNetwork(np.zeros((n, n)), labels.tolist())
    big = gc.consensus_groups(labels[:, None] * 10.0, net)
    assert len(str(big).splitlines()) > HTML_MAX_LINES
    html = big._repr_html_()
    assert html.count("\n") == HTML_MAX_LINES and "more lines" in html


@pytest.mark.parametrize("value,expected", [
    (math.inf, "inf"), (-math.inf, "-inf"), (math.nan, None), (np.float32(0.5), 0.5),
    (np.int64(3), 3), (np.bool_(True), True), (complex(1, -2), [1.0, -2.0]),
    (complex(math.nan, 0), None), (complex(1, math.inf), [1.0, "inf"]),
    (np.array([[1, 2]]), [[1, 2]]), ((1, (2.5, math.inf)), [1, [2.5, "inf"]]),
    ({1: np.nan}, {"1": None}), (None, None), ("x", "x"),
])
def test_one_encoding_of_numbers(value, expected):
    assert to_json(value) == expected


def test_infinite_fields_are_the_string_inf_everywhere(results):
    """An unbounded coupling set: the same encoding in a result and nested
    in another (with the Riccati gain every delta >= the bound (17) works,
    Theorem 1, so the paper example's set is unbounded above)."""
    s = CouplingIntervals(((0.5, math.inf),))
    assert s.to_dict()["intervals"] == [[0.5, "inf"]]
    adm = results["AdmissibleCoupling"]
    assert adm.group.set.supremum == math.inf
    assert adm.to_dict()["group"]["set"]["intervals"][-1][1] == "inf"
    assert adm.group.to_dict()["set"] == adm.group.set.to_dict()


@pytest.mark.parametrize("name,keys", [
    ("Reaches", {"reaches", "exclusive", "common", "roots"}),
    ("PaperComparison", {"network", "seed", "horizon", "long_horizon", "all_match",
                         "rows", "notes"}),
    ("CouplingBounds", {"group", "pattern", "min_re_reduced", "lambda_underline",
                        "min_re_reduced_eigenvalue", "lambda_underline_eigenvalue",
                        "method"}),
    ("CouplingIntervals", {"intervals", "text"}),
])
def test_to_dict_keys_are_the_documented_ones(results, name, keys):
    """Large or undefined fields stay out (the Frobenius order, the
    per-delta data, the discrete fields of a continuous-time bound)."""
    assert set(results[name].to_dict()) == keys


def test_to_dict_adds_properties_and_leaves_out_heavy_fields(results):
    region = results["ConsensusRegion"].to_dict()
    assert "abscissa" not in region and region["extent"] == list(results["ConsensusRegion"].extent)
    sweep = results["PatternSweep"].to_dict()
    assert "patterns" not in sweep and sweep["n_groups"] == results["PatternSweep"].n_groups.tolist()
    pattern = results["AsymptoticPattern"]
    assert pattern.to_dict()["n_groups"] == len(pattern.groups)
