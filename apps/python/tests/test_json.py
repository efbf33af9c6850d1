"""The command line's JSON: written by the binding, read back, and compared with what the
`persistence` binary writes for the same graph when the binary is there."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import graph_persistence as gp
from conftest import simple_random_graph

REPO = pathlib.Path(__file__).resolve().parents[3]
# The keys `persistence diagram` writes (apps/persistence/README.md).
CLI_KEYS = {"order", "floor", "end", "boundary", "vertices", "edges", "excluded_edges", "cut_edges", "diagrams", "total_persistence"}


def cli_binary():
    """The `persistence` binary: $GRAPH_PERSISTENCE_CLI, or a cargo build of it."""
    if os.environ.get("GRAPH_PERSISTENCE_CLI"):
        return pathlib.Path(os.environ["GRAPH_PERSISTENCE_CLI"])
    targets = [pathlib.Path(os.environ["CARGO_TARGET_DIR"])] if os.environ.get("CARGO_TARGET_DIR") else []
    targets.append(REPO / "target")
    for t in targets:
        for profile in ("release", "debug"):
            if (t / profile / "persistence").is_file():
                return t / profile / "persistence"
    return None


def graphs():
    rng = np.random.default_rng(7)
    edges, weights = simple_random_graph(rng, 30, 90, ties=True)
    # Dense ids 0..n-1, all used, so that the command line's vertex count (largest id + 1)
    # is ours (distinct ids).
    _, edges = np.unique(edges, return_inverse=True)
    edges = edges.reshape(-1, 2)
    shifts = rng.integers(-1, 2, size=(len(edges), 2)) * (rng.random((len(edges), 1)) < 0.3)
    return [
        ("open", edges, weights, None, {}),
        ("triangles", edges, weights, None, {"triangles": True, "cycles": True}),
        ("sublevel", edges, weights, None, {"order": "sublevel", "ceiling": 2.0}),
        ("periodic", edges, weights, shifts, {"cycles": True}),
        ("periodic-cut", edges, weights, shifts, {"boundary": "open", "floor": 1.0}),
    ]


@pytest.mark.parametrize("name, edges, weights, shifts, options", graphs(), ids=lambda x: x if isinstance(x, str) else "")
def test_round_trip(name, edges, weights, shifts, options):
    p = gp.persistence(edges, weights, shifts=shifts, **options)
    doc = json.loads(p.to_json(betti_grid=5))
    assert CLI_KEYS - {"floor"} <= set(doc)
    assert ("floor" in doc) == (p.order == "superlevel") and ("ceiling" in doc) == (p.order == "sublevel")
    back = gp.diagrams_from_json(p.to_json())
    assert len(back) == len(p.diagrams)
    for a, b in zip(back, p.diagrams):
        np.testing.assert_array_equal(a, b)
    assert doc["total_persistence"] == [p.total_persistence(d) for d in range(len(p.diagrams))]
    grid = doc["betti_curve"]
    assert grid["betti1"] == p.betti(1, np.array(grid["thresholds"])).tolist()
    if p.boundary == "periodic":
        assert [pt["winding"] for pt in doc["diagrams"][1]["pairs"]] == p.windings.tolist()
    if options.get("cycles"):
        assert [pt["cycle"] for pt in doc["diagrams"][1]["pairs"]] == [c.tolist() for c in p.cycles()]
    assert json.loads(p.to_json(pretty=False)) == json.loads(p.to_json())


def write_csv(path, edges, weights, shifts):
    columns = ["source", "target", "weight"] + (["shift_x", "shift_y", "shift_z"][: shifts.shape[1]] if shifts is not None else [])
    with open(path, "w") as f:
        f.write(",".join(columns) + "\n")
        for k, ((u, v), w) in enumerate(zip(edges, weights)):
            row = [str(u), str(v), repr(float(w))] + ([str(s) for s in shifts[k]] if shifts is not None else [])
            f.write(",".join(row) + "\n")


CLI_FLAGS = {"triangles": ["--triangles"], "cycles": ["--cycles"]}


@pytest.mark.parametrize("name, edges, weights, shifts, options", graphs(), ids=lambda x: x if isinstance(x, str) else "")
def test_same_json_as_the_command_line(tmp_path, name, edges, weights, shifts, options):
    binary = cli_binary()
    if binary is None:
        pytest.skip(
            "the `persistence` binary is not built (cargo build --release -p persistence-cli, or set "
            "GRAPH_PERSISTENCE_CLI); the round trip above still checks the layout"
        )
    csv = tmp_path / f"{name}.csv"
    write_csv(csv, edges, weights, shifts)
    args = [str(binary), "diagram", str(csv), "--betti-grid", "6"]
    for key, value in options.items():
        if key in CLI_FLAGS and value:
            args += CLI_FLAGS[key]
        elif key in ("order", "boundary", "floor", "ceiling"):
            args += [f"--{key}", str(value)]
    out = subprocess.run(args, capture_output=True, text=True, check=True).stdout
    p = gp.persistence(edges, weights, shifts=shifts, **options)
    ours = p.to_json(betti_grid=6)
    assert json.loads(out) == json.loads(ours)
    assert out == ours + "\n"
