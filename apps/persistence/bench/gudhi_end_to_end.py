"""GUDHI on the same job as `persistence diagram`: an edge CSV in, diagrams (JSON) out.

    python3 apps/persistence/bench/gudhi_end_to_end.py GRAPH.csv OUT.json

Superlevel filtration as GUDHI's sublevel one of -weight: every vertex enters with its
strongest edge (insert_batch lowers a face to its cofaces' minimum), every edge at -weight;
persistence over Z/2 with the top dimension computed (the loops), as ours.
"""
import json
import sys
import time

import gudhi
import numpy as np

start = time.perf_counter()
path, out = sys.argv[1], sys.argv[2]
data = np.loadtxt(path, delimiter=",", skiprows=1, dtype=np.float64, ndmin=2)
ids = data[:, :2].astype(np.int64)
st = gudhi.SimplexTree()
st.insert_batch(ids.T, -data[:, 2])
st.compute_persistence(homology_coeff_field=2, min_persistence=0, persistence_dim_max=True)
diagrams = []
for dim in (0, 1):
    pairs = []
    for b, d in st.persistence_intervals_in_dimension(dim):
        if b == d:
            continue
        pairs.append({"birth": -b, "death": None if np.isinf(d) else -d})
    diagrams.append({"dimension": dim, "pairs": pairs})
with open(out, "w") as f:
    json.dump({"diagrams": diagrams}, f)
print(f"gudhi end to end: {time.perf_counter() - start:.2f} s", file=sys.stderr)
