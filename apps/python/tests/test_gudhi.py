"""Diagrams against GUDHI's on the same graphs: a simplex tree filtered by -weight (superlevel)
or weight (sublevel), including ties, negative weights and isolated vertices."""

import numpy as np
import pytest

import graph_persistence as gp
from conftest import gudhi_tree, simple_random_graph, sorted_rows

pytest.importorskip("gudhi", reason="gudhi is not installed (pip install gudhi)")


def assert_same_as_gudhi(p, st, dims):
    for dim in dims:
        ours = sorted_rows(p.gudhi_intervals(dim))
        theirs = sorted_rows(st.persistence_intervals_in_dimension(dim))
        np.testing.assert_array_equal(ours, theirs, err_msg=f"dimension {dim}")


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("ties", [False, True])
def test_superlevel_graphs(seed, ties):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 25))
    edges, weights = simple_random_graph(rng, n, int(rng.integers(1, 3 * n)), ties=ties, negative=True)
    p = gp.persistence(edges, weights, floor=-np.inf)
    assert_same_as_gudhi(p, gudhi_tree(edges, weights, sign=-1), [0, 1])
    # And the array form is GUDHI's negated, essential -inf against GUDHI's +inf.
    np.testing.assert_array_equal(p.diagram(0), -p.gudhi_intervals(0))


@pytest.mark.parametrize("seed", range(8))
def test_sublevel_graphs(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(2, 25))
    edges, weights = simple_random_graph(rng, n, int(rng.integers(1, 3 * n)), ties=seed % 2 == 0)
    p = gp.persistence(edges, weights, order="sublevel")
    assert_same_as_gudhi(p, gudhi_tree(edges, weights, sign=1), [0, 1])
    assert np.all(np.isposinf(p.diagram(1)[:, 1]))


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("order", ["superlevel", "sublevel"])
def test_triangles_against_the_flag_complex(seed, order):
    rng = np.random.default_rng(200 + seed)
    n = int(rng.integers(4, 14))
    edges, weights = simple_random_graph(rng, n, int(rng.integers(n, n * (n - 1) // 2 + 1)), ties=seed % 2 == 1)
    sign = -1 if order == "superlevel" else 1
    options = {"floor": -np.inf} if order == "superlevel" else {}
    p = gp.persistence(edges, weights, order=order, triangles=True, **options)
    assert_same_as_gudhi(p, gudhi_tree(edges, weights, sign=sign, triangles=True), [0, 1, 2])


@pytest.mark.parametrize("seed", range(8))
def test_isolated_vertices_and_vertex_values(seed):
    rng = np.random.default_rng(300 + seed)
    n = int(rng.integers(3, 20))
    edges, weights = simple_random_graph(rng, n, int(rng.integers(1, 2 * n)), ties=True)
    # Sparse ids: vertex k is called 7k - 20; a few extra vertices have no edge at all.
    ids = 7 * np.arange(n + 4) - 20
    strongest = np.full(n + 4, 0.0)
    for (u, v), w in zip(edges, weights):
        strongest[[u, v]] = np.maximum(strongest[[u, v]], w)
    values = strongest + rng.choice([0.0, 0.0, 0.5, 2.0], size=n + 4)
    values[strongest == 0.0] = rng.uniform(0.5, 9.0, size=int(np.sum(strongest == 0.0)))
    p = gp.persistence(ids[edges], weights, vertices=ids, vertex_values=values, floor=-np.inf)
    assert p.vertices == n + 4
    np.testing.assert_array_equal(p.vertex_ids, ids)
    st = gudhi_tree(edges, weights, sign=-1, vertex_values=dict(enumerate(values)))
    assert_same_as_gudhi(p, st, [0, 1])
    # Without values the isolated ones never enter; the sparse ids change nothing.
    bare = gp.persistence(ids[edges], weights, floor=-np.inf)
    dense = gp.persistence(edges, weights, floor=-np.inf)
    for a, b in zip(bare.diagrams, dense.diagrams):
        np.testing.assert_array_equal(a, b)


def test_gudhi_persistence_lists_the_same_intervals(rng):
    edges, weights = simple_random_graph(rng, 15, 40)
    p = gp.persistence(edges, weights)
    st = gudhi_tree(edges, weights, sign=-1)
    ours = sorted((d, b, e) for d, (b, e) in p.gudhi_persistence())
    theirs = sorted((d, b, e) for d, (b, e) in st.persistence(homology_coeff_field=2, persistence_dim_max=True))
    assert ours == theirs
    dims = [d for d, _ in p.gudhi_persistence()]
    assert dims == sorted(dims, reverse=True)
