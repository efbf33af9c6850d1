"""Speed side by side, in one run: 10^6 random edges from numpy arrays to numpy diagrams.

    python apps/python/bench.py [--edges 1000000] [--reps 5] [--no-gudhi]

Three timings of the same graph (n = m/2 vertices, uniform weights, no repeated pair so that
GUDHI's simplicial complex is the same graph):
- this package: ``graph_persistence.persistence(edges, weights)``, end to end (reading the
  arrays, the computation, the numpy diagrams);
- the Rust library alone: its ``persistence()`` on the graph the package built, timed in Rust
  in this process and this build (``_native._library_seconds``);
- GUDHI: a SimplexTree filled from the same arrays (``insert_batch``, filtration -weight), its
  persistence with ``persistence_dim_max=True`` and the two interval arrays.
Medians; GUDHI once by default (it takes seconds). The diagrams are checked equal.
"""

import argparse
import statistics
import time

import numpy as np

import graph_persistence as gp


def random_graph(m, seed):
    rng = np.random.default_rng(seed)
    n = m // 2
    u = rng.integers(0, n, size=2 * m)
    v = rng.integers(0, n, size=2 * m)
    pairs = np.unique(np.stack([np.minimum(u, v), np.maximum(u, v)], axis=1)[u != v], axis=0)
    pairs = pairs[rng.permutation(len(pairs))[:m]]
    return pairs, rng.random(len(pairs))


def median_seconds(reps, f):
    """Median wall time of f(), freeing its result within the time (as the library's timing
    frees its own): the whole cost of a call."""
    times = []
    for _ in range(reps):
        start = time.perf_counter()
        result = f()
        del result
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def gudhi_run(edges, weights):
    import gudhi

    f = -weights
    n = int(edges.max()) + 1
    vertex_f = np.full(n, np.inf)
    np.minimum.at(vertex_f, edges[:, 0], f)
    np.minimum.at(vertex_f, edges[:, 1], f)
    used = np.flatnonzero(np.isfinite(vertex_f))
    st = gudhi.SimplexTree()
    st.insert_batch(used[None, :].astype(np.int32), vertex_f[used])
    st.insert_batch(edges.T.astype(np.int32), f)
    start = time.perf_counter()
    st.compute_persistence(homology_coeff_field=2, persistence_dim_max=True)
    d = [st.persistence_intervals_in_dimension(k) for k in (0, 1)]
    return d, time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--edges", type=int, default=1_000_000)
    parser.add_argument("--reps", type=int, default=7)
    parser.add_argument("--gudhi-reps", type=int, default=1)
    parser.add_argument("--no-gudhi", action="store_true")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()

    edges, weights = random_graph(args.edges, args.seed)
    m = len(edges)
    gp.persistence(edges, weights)  # warm-up: the first big allocations of the process
    # Alternated, so that a change in the machine's load falls on both alike.
    package_times, library_times = [], []
    for _ in range(args.reps):
        package_times.append(median_seconds(1, lambda: gp.persistence(edges, weights)))
        library_times += gp._native._library_seconds(edges, weights, 1)
    package = statistics.median(package_times)
    library = statistics.median(library_times)
    rows = [
        ("graph_persistence.persistence (numpy in, numpy out)", package),
        ("Rust library persistence() alone, same graph", library),
    ]
    gudhi_total = None
    if not args.no_gudhi:
        try:
            import gudhi  # noqa: F401
        except ImportError:
            print("gudhi is not installed: its row is left out (pip install gudhi)")
        else:
            inner = []

            def run():
                d, t = gudhi_run(edges, weights)
                inner.append(t)
                run.diagrams = d

            gudhi_total = median_seconds(args.gudhi_reps, run)
            rows.append(("GUDHI SimplexTree: build + persistence", gudhi_total))
            rows.append(("GUDHI persistence alone (tree built)", statistics.median(inner)))
            p = gp.persistence(edges, weights)
            for k in (0, 1):
                ours = p.gudhi_intervals(k)
                theirs = run.diagrams[k]
                same = np.array_equal(
                    ours[np.lexsort(ours.T[::-1])], theirs[np.lexsort(theirs.T[::-1])]
                )
                print(f"dimension {k}: {len(ours)} points, equal to GUDHI's: {same}")

    print(f"\n{m} edges, {m // 2} vertex ids, medians of {args.reps} runs\n")
    print("| what | seconds | ns/edge |")
    print("|---|---:|---:|")
    for name, t in rows:
        print(f"| {name} | {t:.3f} | {t * 1e9 / m:.0f} |")
    print(f"\npackage / library: {package / library:.2f}x (goal <= 1.3)")
    if gudhi_total is not None:
        print(f"GUDHI / package: {gudhi_total / package:.1f}x (goal >= 20)")


if __name__ == "__main__":
    main()
