"""Every integer dtype and layout numpy can hand over, sparse and extreme ids."""

import numpy as np
import pytest

import graph_persistence as gp
from conftest import simple_random_graph

INTEGER_DTYPES = ["int8", "int16", "int32", "int64", "uint8", "uint16", "uint32", "uint64", ">i4", ">u8", "<i2"]


@pytest.fixture
def graph(rng):
    return simple_random_graph(rng, 40, 100)


@pytest.mark.parametrize("dtype", INTEGER_DTYPES)
def test_every_integer_dtype(graph, dtype):
    edges, weights = graph
    expected = gp.persistence(edges, weights)
    p = gp.persistence(edges.astype(dtype), weights)
    for a, b in zip(p.diagrams, expected.diagrams):
        np.testing.assert_array_equal(a, b)
    assert p.vertex_ids.dtype == np.dtype(dtype).newbyteorder("=")
    np.testing.assert_array_equal(p.vertex_ids, np.unique(edges))


@pytest.mark.parametrize("dtype", ["int8", "uint16", "int64", ">i8"])
def test_shift_dtypes(dtype):
    edges = np.array([[0, 1], [1, 2], [2, 0]])
    p = gp.persistence(edges, [3.0, 2.0, 1.0], shifts=np.array([[0], [0], [1]], dtype=dtype))
    assert p.winding_loops == 1 and p.windings.tolist() == [[1]]
    # One column may come as a flat array.
    q = gp.persistence(edges, [3.0, 2.0, 1.0], shifts=np.array([0, 0, 1], dtype=dtype))
    assert q.windings.tolist() == [[1]]


@pytest.mark.parametrize("dtype", ["float32", "float16", "int64", "uint8", ">f8"])
def test_weight_dtypes(dtype):
    edges = np.array([[0, 1], [1, 2], [0, 2]])
    p = gp.persistence(edges, np.array([3, 2, 1], dtype=dtype))
    np.testing.assert_array_equal(p.diagram(1), [[1.0, -np.inf]])


def test_layouts(graph):
    edges, weights = graph
    expected = gp.persistence(edges, weights)
    wide = np.zeros((len(edges), 5), dtype=np.int32)
    wide[:, 1], wide[:, 3] = edges[:, 0], edges[:, 1]
    weights2 = np.repeat(weights, 2)
    for e, w in [
        (np.asfortranarray(edges), weights),
        (wide[:, 1::2], weights2[::2]),  # strided columns and rows
        (edges[::-1][::-1], weights[::-1][::-1]),
        (edges.tolist(), weights.tolist()),
        (tuple(map(tuple, edges)), tuple(weights)),
    ]:
        p = gp.persistence(e, w)
        for a, b in zip(p.diagrams, expected.diagrams):
            np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    "ids",
    [
        np.array([0, 2**64 - 1, 2**40, 17], dtype=np.uint64),
        np.array([-(2**63), 2**63 - 1, -1, 0], dtype=np.int64),
        np.array([-128, 127, 0, -1], dtype=np.int8),
    ],
)
def test_extreme_and_sparse_ids(ids):
    # A square 0-1-2-3-0 written in these ids.
    square = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    weights = [4.0, 3.0, 2.0, 1.0]
    p = gp.persistence(ids[square], weights)
    np.testing.assert_array_equal(p.vertex_ids, np.sort(ids))
    for a, b in zip(p.diagrams, gp.persistence(square, weights).diagrams):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("ids", [[10, 1000, 10**6], [3, 5, 9]])
def test_ids_that_do_not_occur_are_not_vertices(ids):
    """Sparse ids, and ids with gaps in a narrow range (held as offsets inside)."""
    p = gp.persistence(np.array([[ids[0], ids[1]], [ids[1], ids[2]]]), [2.0, 1.0], keep_zero=True)
    assert p.vertices == 3
    np.testing.assert_array_equal(p.vertex_ids, ids)
    np.testing.assert_array_equal(p.diagram(0), [[2.0, 2.0], [1.0, 1.0], [2.0, -np.inf]])
    assert '"vertices":3' in p.to_json()


def test_empty_inputs():
    for edges in ([], np.empty((0, 2), dtype=np.uint8), np.empty((0, 2))):
        p = gp.persistence(edges, [])
        assert p.vertices == 0 and p.edges == 0
        assert p.diagram(0).shape == (0, 2) and p.diagram(1).shape == (0, 2)
    p = gp.persistence([], [], vertices=np.array([3, 5], dtype=np.int16), vertex_values=[1.0, 2.0])
    assert p.vertex_ids.dtype == np.int16
    np.testing.assert_array_equal(p.diagram(0), [[2.0, -np.inf], [1.0, -np.inf]])
