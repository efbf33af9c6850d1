"""Shared helpers: random graphs, GUDHI's simplex tree of a graph, row-order-free comparison."""

import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(20261101)


def simple_random_graph(rng, n, m, *, ties=False, negative=False):
    """A random simple graph (no self-loops, no parallel edges) on up to n vertices."""
    pairs = {tuple(sorted(rng.choice(n, size=2, replace=False))) for _ in range(m)} if n >= 2 else set()
    edges = np.array(sorted(pairs), dtype=np.int64).reshape(-1, 2)
    rng.shuffle(edges)
    if ties:
        weights = rng.integers(1, 6, size=len(edges)) / 2.0
    else:
        weights = rng.uniform(0.1, 10.0, size=len(edges))
    if negative:
        weights = weights - 2.5
    return edges, weights


def sorted_rows(a):
    """The rows of a (k, 2) array in lexicographic order, for comparing diagrams as multisets."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
    return a[np.lexsort((a[:, 1], a[:, 0]))]


def gudhi_tree(edges, weights, *, sign, triangles=False, vertex_values=None):
    """GUDHI's simplex tree of the graph filtered by sign * weight (sign = -1: superlevel).

    Vertices enter at the best of their edges (or their explicit value); with triangles, every
    3-clique is filled at its last edge.
    """
    gudhi = pytest.importorskip("gudhi", reason="gudhi is not installed (pip install gudhi)")
    st = gudhi.SimplexTree()
    f = sign * np.asarray(weights, dtype=np.float64)
    if vertex_values is not None:
        for v, x in vertex_values.items():
            st.insert([int(v)], filtration=sign * x)
    else:
        best = {}
        for (u, v), x in zip(edges, f):
            for w in (int(u), int(v)):
                best[w] = min(best.get(w, np.inf), x)
        for w, x in best.items():
            st.insert([w], filtration=x)
    for (u, v), x in zip(edges, f):
        st.insert([int(u), int(v)], filtration=x)
    if triangles:
        st.expansion(2)
    # persistence_dim_max: without it GUDHI skips the top dimension (loops of a bare graph).
    st.compute_persistence(homology_coeff_field=2, persistence_dim_max=True)
    return st
