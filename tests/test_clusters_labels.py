"""Integer labels 0..N-1 (the counting route of the clustering parser)
against the partition they stand for, built by hand."""

import numpy as np
import pytest

from gcons_control._clusters import parse_clusters


@pytest.mark.parametrize("labels", [
    [0, 0, 1, 1, 2, 2],                 # cluster by cluster
    [2, 0, 1, 0, 2, 1],                 # any order: still their numbers
    [1, 1, 0, 3, 2, 3],
    [0, 2, 2, 0, 5, 5],                 # a gap: numbered by first appearance
    [7, 7, 10**12, 3, 3, 10**12],       # large numbers: no count of that size
    [-1, -1, 0, 0, 1, 1],
])
def test_integer_labels_give_their_partition(labels):
    lab, order, offsets, names = parse_clusters(np.array(labels), len(labels))
    uniq = sorted(set(labels))
    if uniq == list(range(len(uniq))):
        expect_names = tuple(uniq)                       # the numbers themselves
    else:
        expect_names = tuple(dict.fromkeys(labels))      # first appearance
    assert names == expect_names
    for c, name in enumerate(names):
        members = [i for i, x in enumerate(labels) if x == name]
        assert order[offsets[c]:offsets[c + 1]].tolist() == members
        assert all(lab[i] == c for i in members)
