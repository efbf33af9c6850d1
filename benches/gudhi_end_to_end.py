"""`persistence diagram` against GUDHI on the same job, end to end: an edge CSV in, the
diagrams out as JSON, each run as a fresh process, alternately, medians of the repeats.

    python3 benches/gudhi_end_to_end.py GRAPH.csv [--cli target/release/persistence]
                                         [--reps 5] [--workdir DIR]

What is timed (wall clock from the start of the process to its exit, and its CPU time):
- ours: `persistence diagram GRAPH.csv --parallel first > OUT.json` (reading and parsing the
  CSV, the filtration, writing the JSON to a file; `--parallel first` because a simplex tree
  cannot hold parallel edges, so both compute the same diagrams);
- GUDHI: `python3 THIS_SCRIPT --gudhi-job GRAPH.csv OUT.json`, a Python process that imports
  numpy and gudhi, reads the CSV with `numpy.loadtxt`, fills a `SimplexTree` with
  `insert_batch` (the superlevel filtration as GUDHI's sublevel one of -weight: every vertex
  enters with its strongest edge, as `insert_batch` lowers a face to its cofaces' minimum),
  computes persistence over Z/2 with the top dimension (the loops, as ours) and writes the
  diagrams in the same JSON shape (`json.dumps` of the intervals as `{"birth", "death"}`
  objects). It reports its own phases on stderr, shown as medians.

After the timed rounds the two outputs are compared: the same points in dimensions 0 and 1
(as multisets of exact (birth, death) values; GUDHI's zero-length points left out, as ours).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time


def gudhi_job(path, out):
    """GUDHI on the job, phases timed (this runs in its own process)."""
    t0 = time.perf_counter()
    import gudhi
    import numpy as np

    t1 = time.perf_counter()
    data = np.loadtxt(path, delimiter=",", skiprows=1, dtype=np.float64, ndmin=2)
    ids = data[:, :2].astype(np.int64)
    t2 = time.perf_counter()
    st = gudhi.SimplexTree()
    st.insert_batch(ids.T, -data[:, 2])
    t3 = time.perf_counter()
    st.compute_persistence(homology_coeff_field=2, min_persistence=0, persistence_dim_max=True)
    t4 = time.perf_counter()
    diagrams = []
    for dim in (0, 1):
        intervals = st.persistence_intervals_in_dimension(dim).tolist()
        pairs = [{"birth": -b, "death": None if d == float("inf") else -d}
                 for b, d in intervals if b != d]
        diagrams.append({"dimension": dim, "pairs": pairs})
    with open(out, "w") as f:
        f.write(json.dumps({"diagrams": diagrams}))
    t5 = time.perf_counter()
    phases = {"import": t1 - t0, "read": t2 - t1, "build": t3 - t2,
              "persistence": t4 - t3, "write": t5 - t4}
    print("phases " + json.dumps(phases), file=sys.stderr)


def timed(cmd, stdout=None):
    """Wall-clock and CPU seconds (user + system) of one child process, and its stderr."""
    before = os.times()
    start = time.perf_counter()
    done = subprocess.run(cmd, stdout=stdout, stderr=subprocess.PIPE, text=True, check=True)
    wall = time.perf_counter() - start
    after = os.times()
    cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
    return wall, cpu, done.stderr


def points(path):
    with open(path) as f:
        doc = json.load(f)
    return {d["dimension"]: sorted((p["birth"], p["death"] if p["death"] is not None else float("inf"))
                                   for p in d["pairs"]) for d in doc["diagrams"]}


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--gudhi-job":
        gudhi_job(sys.argv[2], sys.argv[3])
        return
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("graph")
    parser.add_argument("--cli", default="target/release/persistence")
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--workdir", default=".")
    args = parser.parse_args()
    ours_out = os.path.join(args.workdir, "ours.json")
    gudhi_out = os.path.join(args.workdir, "gudhi.json")
    ours_cmd = [args.cli, "diagram", args.graph, "--parallel", "first"]
    gudhi_cmd = [sys.executable, os.path.abspath(__file__), "--gudhi-job", args.graph, gudhi_out]
    rows = {"ours": [], "gudhi": []}
    phases = []
    ratios = []
    for r in range(args.reps):
        with open(ours_out, "w") as f:
            ours = timed(ours_cmd, stdout=f)
        gudhi = timed(gudhi_cmd)
        rows["ours"].append(ours[:2])
        rows["gudhi"].append(gudhi[:2])
        ratios.append(gudhi[0] / ours[0])
        line = [l for l in gudhi[2].splitlines() if l.startswith("phases ")][-1]
        phases.append(json.loads(line[len("phases "):]))
        print(f"round {r + 1}: ours {ours[0]:.3f} s (CPU {ours[1]:.3f} s), "
              f"GUDHI {gudhi[0]:.2f} s (CPU {gudhi[1]:.2f} s), ratio {ratios[-1]:.1f}", flush=True)
    med = {k: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v)) for k, v in rows.items()}
    print(f"\nmedians of {args.reps} alternated rounds, {args.graph}:")
    print(f"  persistence diagram: {med['ours'][0]:.3f} s wall, {med['ours'][1]:.3f} s CPU")
    print(f"  GUDHI (Python):      {med['gudhi'][0]:.2f} s wall, {med['gudhi'][1]:.2f} s CPU")
    print("  GUDHI's phases:      " + ", ".join(
        f"{k} {statistics.median(p[k] for p in phases):.2f} s" for k in phases[0]))
    print(f"  GUDHI / ours: {med['gudhi'][0] / med['ours'][0]:.1f}x wall (median of the rounds' "
          f"ratios {statistics.median(ratios):.1f}x), {med['gudhi'][1] / med['ours'][1]:.1f}x CPU")
    ours_points, gudhi_points = points(ours_out), points(gudhi_out)
    same = all(ours_points[d] == gudhi_points[d] for d in (0, 1))
    print(f"  the same diagrams: {same} "
          f"({len(ours_points[0])} + {len(ours_points[1])} points)")
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()
