"""The periodic quotient against brute force: winding lattices recomputed from scratch (a
spanning tree per component, offsets in the cover, the shift sums of the other edges) at every
step of the filtration, with integer Hermite normal forms for "did the lattice grow" and
ranks for the spanning thresholds."""

import numpy as np
import pytest

import graph_persistence as gp


def hnf(vectors, d):
    """The Hermite normal form of the integer row span of `vectors` (a canonical basis), as a
    tuple of rows: equal lattices give equal forms."""
    rows = [list(map(int, v)) for v in vectors if any(v)]
    basis = []
    col = 0
    while rows and col < d:
        # Euclid on column `col` until one row holds the gcd and the others are 0 there.
        while True:
            nonzero = [r for r in rows if r[col] != 0]
            if len(nonzero) <= 1:
                break
            nonzero.sort(key=lambda r: abs(r[col]))
            pivot = nonzero[0]
            for r in nonzero[1:]:
                q = r[col] // pivot[col]
                for k in range(d):
                    r[k] -= q * pivot[k]
        nonzero = [r for r in rows if r[col] != 0]
        if nonzero:
            pivot = nonzero[0]
            if pivot[col] < 0:
                pivot[:] = [-x for x in pivot]
            basis.append(pivot)
            rows = [r for r in rows if r is not pivot]
        rows = [r for r in rows if any(r)]
        col += 1
    # Reduce above the pivots so that the form is unique.
    for i, b in enumerate(basis):
        c = next(k for k in range(d) if b[k] != 0)
        for a in basis[:i]:
            q = a[c] // b[c]
            for k in range(d):
                a[k] -= q * b[k]
    return tuple(tuple(b) for b in basis)


def component_lattices(n, edges, shifts, d):
    """Per component of the graph on these edges: its vertices and the windings of its cycles."""
    adjacency = [[] for _ in range(n)]
    for k, (u, v) in enumerate(edges):
        adjacency[u].append((v, k, 1))
        adjacency[v].append((u, k, -1))
    offset = [None] * n
    comp = [-1] * n
    windings = []
    for root in range(n):
        if comp[root] != -1 or not adjacency[root]:
            continue
        c = len(windings)
        windings.append([])
        comp[root] = c
        offset[root] = np.zeros(d, dtype=np.int64)
        stack = [root]
        tree = set()
        while stack:
            x = stack.pop()
            for y, k, direction in adjacency[x]:
                if comp[y] == -1:
                    comp[y] = c
                    offset[y] = offset[x] + direction * shifts[k]
                    tree.add(k)
                    stack.append(y)
        for k, (u, v) in enumerate(edges):
            if comp[u] == c and k not in tree:
                windings[c].append(offset[u] + shifts[k] - offset[v])
    return comp, windings


def brute_force(n, edges, weights, shifts, d):
    """Walks the superlevel filtration edge by edge (weights distinct): the births of loops
    that enlarge their component's lattice, and the spanning thresholds."""
    order = np.argsort(-weights, kind="stable")
    winding_births = []
    rank_thresholds = [np.nan] * d
    axis_thresholds = [np.nan] * d
    for i in range(1, len(order) + 1):
        now = order[:i]
        comp_after, lat_after = component_lattices(n, edges[now], shifts[now], d)
        k = order[i - 1]
        u, v = edges[k]
        comp_before, lat_before = component_lattices(n, edges[now[:-1]], shifts[now[:-1]], d)
        closes = comp_before[u] != -1 and comp_before[u] == comp_before[v]
        if closes and hnf(lat_after[comp_after[u]], d) != hnf(lat_before[comp_before[u]], d):
            winding_births.append(weights[k])
        for c in lat_after:
            if not c:
                continue
            r = np.linalg.matrix_rank(np.array(c, dtype=float))
            for j in range(r):
                if np.isnan(rank_thresholds[j]):
                    rank_thresholds[j] = weights[k]
            for axis in range(d):
                if np.isnan(axis_thresholds[axis]) and any(w[axis] != 0 for w in c):
                    axis_thresholds[axis] = weights[k]
    return sorted(winding_births), rank_thresholds, axis_thresholds


def square_grid(L, rng):
    """The periodic L × L square grid: edges right and up, shifted where they wrap."""
    edges, shifts = [], []
    for x in range(L):
        for y in range(L):
            v = x * L + y
            edges.append((v, ((x + 1) % L) * L + y))
            shifts.append((1 if x == L - 1 else 0, 0))
            edges.append((v, x * L + (y + 1) % L))
            shifts.append((0, 1 if y == L - 1 else 0))
    weights = rng.permutation(len(edges)) + 1.0
    return np.array(edges), weights, np.array(shifts)


def check(n, edges, weights, shifts, d):
    p = gp.persistence(edges, weights, shifts=shifts)
    assert p.boundary == "periodic"
    births, ranks, axes = brute_force(n, edges, weights, shifts, d)
    w = p.windings
    winds = np.any(w != 0, axis=1)
    assert p.winding_loops == len(births) == int(winds.sum())
    np.testing.assert_array_equal(np.sort(p.diagram(1)[winds, 0]), births)
    np.testing.assert_array_equal(p.rank_thresholds, ranks)
    np.testing.assert_array_equal(p.axis_thresholds, axes)
    return p


@pytest.mark.parametrize("L", [2, 3, 4])
@pytest.mark.parametrize("seed", range(3))
def test_square_grid_windings_and_spanning(L, seed):
    rng = np.random.default_rng(10 * L + seed)
    edges, weights, shifts = square_grid(L, rng)
    p = check(L * L, edges, weights, shifts, 2)
    # The whole grid wraps both ways: rank 2 is reached, by a loop winding along each axis.
    assert not np.isnan(p.rank_thresholds).any()
    assert p.winding_loops >= 2
    # Open: the wrapping edges are cut and no loop winds.
    cut = gp.persistence(edges, weights, shifts=shifts, boundary="open")
    assert cut.cut_edges == 2 * L and cut.windings is None


@pytest.mark.parametrize("seed", range(10))
@pytest.mark.parametrize("d", [1, 2, 3])
def test_random_periodic_multigraphs(seed, d):
    """Parallel edges, shifts in {-2..2}^d: lattices that grow without gaining rank too."""
    rng = np.random.default_rng(1000 * d + seed)
    n = int(rng.integers(2, 8))
    m = int(rng.integers(n, 3 * n + 2))
    u = rng.integers(0, n, size=m)
    v = (u + rng.integers(1, n, size=m)) % n
    edges = np.stack([u, v], axis=1)
    shifts = rng.integers(-2, 3, size=(m, d)) * (rng.random((m, 1)) < 0.6)
    weights = rng.permutation(m) + 1.0
    check(n, edges, weights, shifts, d)


def test_cycles_walk_their_winding(rng):
    """A representative cycle is a closed walk whose shifts sum to the loop's winding."""
    edges, weights, shifts = square_grid(4, rng)
    p = gp.persistence(edges, weights, shifts=shifts, cycles=True)
    for cycle, directions, winding in zip(p.cycles(), p.cycle_directions(), p.windings):
        at = edges[cycle[0], 0]
        start = at
        total = np.zeros(2, dtype=np.int64)
        for k, s in zip(cycle, directions):
            a, b = edges[k] if s == 1 else edges[k][::-1]
            assert a == at
            at = b
            total += s * shifts[k]
        assert at == start
        np.testing.assert_array_equal(total, winding)
