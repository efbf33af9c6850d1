"""The result object's conventions, summaries, distances, densities and the batch."""

import numpy as np
import pytest

import graph_persistence as gp
from conftest import simple_random_graph, sorted_rows

# The example of apps/persistence/README.md.
README_EDGES = np.array([[0, 1], [2, 3], [1, 2], [0, 2]])
README_WEIGHTS = np.array([5.0, 4.0, 2.0, 1.5])


def test_the_readme_example():
    p = gp.persistence(README_EDGES, README_WEIGHTS)
    np.testing.assert_array_equal(p.diagram(0), [[4.0, 2.0], [5.0, -np.inf]])
    np.testing.assert_array_equal(p.diagram(1), [[1.5, -np.inf]])
    np.testing.assert_array_equal(p.diagram(0, essential="end"), [[4.0, 2.0], [5.0, 0.0]])
    np.testing.assert_array_equal(p.diagram(0, essential="drop"), [[4.0, 2.0]])
    assert p.diagram(2).shape == (0, 2)
    assert (p.total_persistence(0), p.total_persistence(1), p.total_persistence(0, p=2)) == (7.0, 1.5, 29.0)
    assert (p.order, p.boundary, p.end, p.vertices, p.edges) == ("superlevel", "open", 0.0, 4, 4)
    thresholds, betti = p.betti_curve(0)
    np.testing.assert_array_equal(thresholds, [5.0, 4.0, 2.0])
    np.testing.assert_array_equal(betti, [1, 2, 1])
    assert [p.betti(0, t) for t in (6.0, 5.0, 4.0, 2.5, 2.0, -1.0)] == [0, 1, 2, 2, 1, 1]
    grid = gp.linear_grid(5.0, 0.0, 6)
    np.testing.assert_array_equal(p.betti(1, grid), [0, 0, 0, 0, 1, 1])
    assert p.betti(0, np.array([[6.0], [4.0]])).shape == (2, 1)
    assert p.windings is None and p.rank_thresholds is None and p.winding_loops == 0
    assert "points=[2, 1]" in repr(p)


def test_sublevel_essential_is_plus_inf_and_end_is_the_last_value():
    p = gp.persistence(README_EDGES, README_WEIGHTS, order="sublevel")
    assert np.isposinf(p.diagram(0)[-1, 1]) and p.end == 5.0
    np.testing.assert_array_equal(p.gudhi_intervals(0), p.diagram(0))
    capped = gp.persistence(README_EDGES, README_WEIGHTS, order="sublevel", ceiling=3.0)
    assert capped.excluded_edges == 2 and capped.end == 3.0


@pytest.mark.parametrize("seed", range(5))
def test_summaries_agree_with_the_arrays(seed):
    rng = np.random.default_rng(seed)
    edges, weights = simple_random_graph(rng, 30, 70, ties=True)
    p = gp.persistence(edges, weights, triangles=True, floor=1.0)
    for dim in range(3):
        d = p.diagram(dim, essential="end")
        assert p.total_persistence(dim) == pytest.approx(np.abs(d[:, 1] - d[:, 0]).sum())
        # β at t counts the points alive there: birth >= t > death (superlevel).
        raw = p.diagram(dim)
        for t in np.linspace(0.5, 3.5, 13):
            assert p.betti(dim, t) == int(np.sum((raw[:, 0] >= t) & (raw[:, 1] < t)))


def test_batch_equals_one_by_one(rng):
    graphs = [simple_random_graph(rng, 40, 90) for _ in range(12)]
    periodic = (np.array([[0, 1], [1, 2], [2, 0]]), [3.0, 2.0, 1.0], [[0], [0], [1]])
    batch = gp.persistence_batch(graphs + [periodic, {"edges": graphs[0][0], "weights": graphs[0][1]}], cycles=True)
    assert len(batch) == 14
    for (e, w), p in zip(graphs, batch):
        q = gp.persistence(e, w, cycles=True)
        for a, b in zip(p.diagrams, q.diagrams):
            np.testing.assert_array_equal(a, b)
        assert [c.tolist() for c in p.cycles()] == [c.tolist() for c in q.cycles()]
    assert batch[12].boundary == "periodic" and batch[12].winding_loops == 1
    assert gp.persistence_batch([]) == []


def gudhi_or_skip():
    return pytest.importorskip("gudhi", reason="gudhi is not installed (pip install gudhi)")


@pytest.mark.parametrize("seed", range(6))
def test_bottleneck_against_gudhi(seed):
    gudhi = gudhi_or_skip()
    rng = np.random.default_rng(seed)
    a = np.sort(rng.uniform(0, 10, size=(rng.integers(0, 12), 2)), axis=1)[:, ::-1]
    b = np.sort(rng.uniform(0, 10, size=(rng.integers(0, 12), 2)), axis=1)[:, ::-1]
    # GUDHI wants birth < death: its form of these superlevel points is the negation, which
    # leaves every L∞ distance as it is.
    assert gp.bottleneck(a, b) == pytest.approx(gudhi.bottleneck_distance(-a, -b, 0), abs=1e-12)
    assert gp.bottleneck(a, b) == gp.bottleneck(b, a)


def brute_wasserstein(a, b, p):
    """The augmented assignment problem solved by scipy, ground metric L∞."""
    from scipy.optimize import linear_sum_assignment

    n, m = len(a), len(b)
    cost = np.zeros((n + m, n + m))
    diag_a = np.abs(a[:, 1] - a[:, 0]) / 2
    diag_b = np.abs(b[:, 1] - b[:, 0]) / 2
    cost[:n, :m] = np.max(np.abs(a[:, None, :] - b[None, :, :]), axis=2) if n and m else 0
    cost[:n, m:] = diag_a[:, None]
    cost[n:, :m] = diag_b[None, :]
    cost = cost**p
    r, c = linear_sum_assignment(cost)
    return cost[r, c].sum() ** (1 / p)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("p", [1.0, 2.0])
def test_wasserstein_against_an_assignment(seed, p):
    pytest.importorskip("scipy")
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, 10, size=(rng.integers(1, 10), 2))
    b = rng.uniform(0, 10, size=(rng.integers(1, 10), 2))
    assert gp.wasserstein(a, b, p) == pytest.approx(brute_wasserstein(a, b, p), rel=1e-12)


def test_essential_policies():
    a = np.array([[5.0, -np.inf], [3.0, 1.0]])
    b = np.array([[4.0, -np.inf], [3.0, 1.0]])
    assert gp.bottleneck(a, b, essential="match") == 1.0
    assert gp.bottleneck(a, b, end=0.0) == 1.0
    assert gp.bottleneck(a, b[1:], essential="match") == np.inf
    # (5, 0) takes (3, 1) at cost 2 and a's (3, 1) goes to the diagonal at cost 1.
    assert gp.bottleneck(a, b[1:], end=0.0) == 2.0
    assert gp.wasserstein(a, b, 1.0, end=0.0) == 1.0


def test_density_is_a_mean_histogram():
    rng = np.random.default_rng(3)
    diagrams = [rng.uniform(0, 1, size=(20, 2)) for _ in range(4)]
    diagrams[0][0, 1] = -np.inf
    dens = gp.diagram_density(diagrams, 0.0, 1.0, 5, end=0.5)
    closed = np.concatenate(diagrams)
    closed[0, 1] = 0.5
    hist, _, _ = np.histogram2d(closed[:, 0], closed[:, 1], bins=5, range=[[0, 1], [0, 1]])
    np.testing.assert_allclose(dens.counts, hist / 4)
    np.testing.assert_allclose(dens.edges, np.linspace(0, 1, 6))
    assert dens.outside == 0


def test_cycles_are_closed_walks_of_edge_rows(rng):
    edges, weights = simple_random_graph(rng, 12, 30)
    p = gp.persistence(edges, weights, cycles=True, triangles=True)
    assert len(p.cycles()) == len(p.diagram(1))
    for cycle, directions in zip(p.cycles(), p.cycle_directions()):
        walk = [edges[k] if s == 1 else edges[k][::-1] for k, s in zip(cycle, directions)]
        assert all(walk[i][1] == walk[(i + 1) % len(walk)][0] for i in range(len(walk)))
        # The birth edge comes first: its weight is the loop's birth.
    births = [weights[c[0]] for c in p.cycles()]
    np.testing.assert_array_equal(births, p.diagram(1)[:, 0])
    for death_cycle, (b, d) in zip(p.death_cycles(), p.diagram(1)):
        assert (death_cycle is None) == np.isinf(d)
