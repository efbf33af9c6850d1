"""networkx, scipy.sparse and pandas builders give what persistence() gives on the arrays."""

import numpy as np
import pytest

import graph_persistence as gp
from conftest import simple_random_graph


def assert_same(a, b):
    assert len(a.diagrams) == len(b.diagrams)
    for x, y in zip(a.diagrams, b.diagrams):
        np.testing.assert_array_equal(x, y)
    assert (a.vertices, a.edges, a.winding_loops) == (b.vertices, b.edges, b.winding_loops)


def test_networkx_integer_labels(rng):
    nx = pytest.importorskip("networkx")
    edges, weights = simple_random_graph(rng, 30, 80)
    g = nx.Graph()
    g.add_nodes_from(range(35))  # five isolated nodes
    for (u, v), w in zip(edges, weights):
        g.add_edge(int(u), int(v), force=w)
    p = gp.from_networkx(g, weight="force")
    assert_same(p, gp.persistence(edges, weights, vertices=np.arange(35)))
    assert p.vertices == 35
    np.testing.assert_array_equal(p.vertex_ids, np.arange(35))


def test_networkx_labels_multigraph_shifts_and_values():
    nx = pytest.importorskip("networkx")
    g = nx.MultiGraph()
    g.add_node("c", level=9.0)
    g.add_node("a", level=5.0)
    g.add_node("b", level=5.0)
    g.add_edge("a", "b", weight=3.0)
    g.add_edge("a", "b", weight=2.0, s=(1, 0))  # parallel edge, wrapping along x
    g.add_edge("b", "c", weight=1.0)
    p = gp.from_networkx(g, shift="s", value="level")
    direct = gp.persistence(
        np.array([[1, 2], [1, 2], [2, 0]]),
        [3.0, 2.0, 1.0],
        shifts=[[0, 0], [1, 0], [0, 0]],
        vertices=[0, 1, 2],
        vertex_values=[9.0, 5.0, 5.0],
    )
    assert_same(p, direct)
    assert p.winding_loops == 1
    # a and b enter at 5 apart, meet at 3; c (at 9) absorbs them at 1.
    np.testing.assert_array_equal(p.diagram(0), [[5.0, 3.0], [5.0, 1.0], [9.0, -np.inf]])


def test_networkx_errors():
    nx = pytest.importorskip("networkx")
    g = nx.Graph()
    g.add_edge("x", "y")
    with pytest.raises(ValueError, match=r"edge 0 \('x', 'y'\) has no 'weight' attribute"):
        gp.from_networkx(g)
    g = nx.Graph()
    g.add_edge("x", "x", weight=1.0)
    with pytest.raises(ValueError, match="edge 0 is a self-loop on vertex 'x'"):
        gp.from_networkx(g)


def test_scipy_upper_and_coo(rng):
    sp = pytest.importorskip("scipy.sparse")
    edges, weights = simple_random_graph(rng, 20, 50)
    n = 22
    upper = sp.coo_matrix((weights, (edges.min(axis=1), edges.max(axis=1))), shape=(n, n))
    symmetric = (upper + upper.T).tocsr()
    expected = gp.persistence(edges, weights, vertices=np.arange(n))
    for m in (symmetric, symmetric.tocsc(), sp.csr_array(symmetric), symmetric.toarray()):
        assert_same(gp.from_scipy(m), expected)
    coo = sp.coo_matrix((weights, (edges[:, 0], edges[:, 1])), shape=(n, n))
    assert_same(gp.from_scipy(coo, entries="coo", cycles=True), gp.persistence(edges, weights, vertices=np.arange(n), cycles=True))
    # Explicit zeros are edges of weight 0 (within the default floor 0).
    z = sp.csr_matrix((np.array([0.0, 1.0]), (np.array([0, 1]), np.array([1, 2]))), shape=(3, 3))
    assert gp.from_scipy(z).edges == 2


def test_scipy_errors():
    sp = pytest.importorskip("scipy.sparse")
    with pytest.raises(ValueError, match="must be square"):
        gp.from_scipy(sp.csr_matrix((2, 3)))
    with pytest.raises(ValueError, match="'upper' or 'coo'"):
        gp.from_scipy(sp.csr_matrix((2, 2)), entries="lower")
    diagonal = sp.coo_matrix((np.array([1.0]), (np.array([1]), np.array([1]))), shape=(2, 2))
    with pytest.raises(ValueError, match="edge 0 is a self-loop on vertex 1"):
        gp.from_scipy(diagonal, entries="coo")


def test_pandas_columns_and_shifts(rng):
    pd = pytest.importorskip("pandas")
    edges, weights = simple_random_graph(rng, 25, 60)
    shifts = rng.integers(-1, 2, size=(len(edges), 3))
    df = pd.DataFrame(
        {"source": edges[:, 0], "target": edges[:, 1], "weight": weights, "shift_x": shifts[:, 0], "shift_y": shifts[:, 1], "shift_z": shifts[:, 2], "note": "x"},
        index=np.arange(len(edges))[::-1] * 3,
    )
    assert_same(gp.from_pandas(df), gp.persistence(edges, weights, shifts=shifts))
    assert_same(gp.from_pandas(df[["source", "target", "weight"]]), gp.persistence(edges, weights))
    two = df.drop(columns="shift_z")
    assert_same(gp.from_pandas(two), gp.persistence(edges, weights, shifts=shifts[:, :2]))
    renamed = df.rename(columns={"shift_x": "sx", "shift_y": "sy", "source": "i", "target": "j", "weight": "F"}).drop(columns="shift_z")
    assert_same(
        gp.from_pandas(renamed, source="i", target="j", weight="F", shifts=["sx", "sy"], boundary="open"),
        gp.persistence(edges, weights, shifts=shifts[:, :2], boundary="open"),
    )
    nullable = df.astype({"source": "Int64", "target": "UInt32", "weight": "Float64"})
    assert_same(gp.from_pandas(nullable), gp.persistence(edges, weights, shifts=shifts))


def test_pandas_errors():
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame({"source": [0, 1], "target": [1, 2], "weight": [1.0, 2.0]})
    with pytest.raises(ValueError, match="no column 'weight'"):
        gp.from_pandas(df.drop(columns="weight"))
    with pytest.raises(ValueError, match="shift_x, then shift_y"):
        gp.from_pandas(df.assign(shift_y=[0, 1]))
    with pytest.raises(ValueError, match="edge 1 has no target"):
        gp.from_pandas(df.astype({"target": "Int64"}).assign(target=pd.array([1, None], dtype="Int64")))
    with pytest.raises(ValueError, match="edge 1 has weight NaN"):
        gp.from_pandas(df.assign(weight=[1.0, np.nan]))
    with pytest.raises(TypeError, match="integer array"):
        gp.from_pandas(df.assign(source=["a", "b"]))
    assert gp.from_pandas(df.iloc[:0]).edges == 0
