"""Bad input raises ValueError or TypeError with a one-line message naming the edge and what
is wrong, never anything that takes the interpreter down."""

import numpy as np
import pytest

import graph_persistence as gp

E = np.array([[0, 1], [1, 2], [2, 0]])
W = np.array([3.0, 2.0, 1.0])


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"edges": [[5, 6], [7, 7]], "weights": [1, 2]}, ValueError, "edge 1 is a self-loop on vertex 7"),
        ({"weights": [3.0, np.nan, 1.0]}, ValueError, "edge 1 has weight NaN: weights must be finite numbers"),
        ({"weights": [3.0, 2.0, -np.inf]}, ValueError, "edge 2 has weight -inf: weights must be finite numbers"),
        ({"weights": [1.0, 2.0]}, ValueError, "weights has 2 entries but edges has 3 rows"),
        ({"weights": [[1.0, 2.0, 3.0]]}, ValueError, r"weights must have shape \(m,\)"),
        ({"weights": ["a", "b", "c"]}, TypeError, "weights must be a real-valued array, got dtype <U1"),
        ({"weights": [True, False, True]}, TypeError, "weights must be a real-valued array, got dtype bool"),
        ({"edges": E.astype(float)}, TypeError, "edges must be an integer array of shape \\(m, 2\\), got dtype float64"),
        ({"edges": E.astype(bool)}, TypeError, "edges must be an integer array"),
        ({"edges": [[0, 1, 2]]}, ValueError, r"edges must have shape \(m, 2\), got shape \[1, 3\]"),
        ({"edges": [0, 1, 2]}, ValueError, r"edges must have shape \(m, 2\), got shape \[3\]"),
        ({"edges": [[0, 1], [1]]}, TypeError, "edges: numpy cannot make an array of it"),
        ({"shifts": [[0], [0]]}, ValueError, "shifts has 2 rows but edges has 3"),
        ({"shifts": np.zeros((3, 4), int)}, ValueError, "shifts must have 1 to 3 columns"),
        ({"shifts": [[0], [0], [2**40]]}, ValueError, "edge 2 has shift component 1099511627776, beyond the 32-bit range"),
        ({"shifts": [[0.5], [0], [1]]}, TypeError, "shifts must be an integer array, got dtype float64"),
        ({"boundary": "periodic"}, ValueError, "boundary='periodic' needs shifts"),
        ({"boundary": "torus"}, ValueError, "boundary must be 'open' or 'periodic', got \"torus\""),
        ({"order": "down"}, ValueError, "order must be 'superlevel' or 'sublevel', got \"down\""),
        ({"order": "sublevel", "floor": 1.0}, ValueError, "floor applies to order='superlevel'"),
        ({"ceiling": 1.0}, ValueError, "ceiling applies to order='sublevel'"),
        ({"floor": np.nan}, ValueError, "floor must be a number \\(or -inf\\), got NaN"),
        ({"vertex_values": [1.0, 2.0, 3.0]}, ValueError, "vertex_values needs vertices"),
        ({"vertices": [0, 1]}, ValueError, "edge 1 names vertex 2, which is not in vertices"),
        ({"vertices": [0, 1, 2, 1]}, ValueError, "vertex 1 appears more than once in vertices"),
        ({"vertices": [0, 1, 2], "vertex_values": [3.0, 3.0]}, ValueError, "vertex_values has 2 entries but vertices has 3"),
        ({"vertices": [0, 1, 2], "vertex_values": [3.0, np.inf, 3.0]}, ValueError, "vertex 1 has value inf: vertex values must be finite"),
        ({"vertices": [0.0, 1.0, 2.0]}, TypeError, "vertices must be an integer array, got dtype float64"),
        ({"vertices": np.array([0, 1, 2, 300]), "edges": E.astype(np.int8)}, ValueError, r"vertices: id 300 does not fit the dtype of edges \(int8\)"),
        ({"vertices": [[0, 1, 2]]}, ValueError, r"vertices must be one-dimensional, got shape \[1, 3\]"),
        ({"vertices": [0, 1, 2], "vertex_values": [[3.0, 3.0, 3.0]]}, ValueError, "vertex_values must be one-dimensional"),
    ],
)
def test_bad_input(kwargs, error, message):
    args = {"edges": E, "weights": W, **kwargs}
    with pytest.raises(error, match=message) as info:
        gp.persistence(args.pop("edges"), args.pop("weights"), **args)
    assert "\n" not in str(info.value)


def test_vertex_after_its_edge_names_the_input_id():
    with pytest.raises(ValueError, match="vertex 20 has value 1 but its edge 1 has weight 2: in a superlevel filtration"):
        gp.persistence(E * 10, W, vertices=[0, 10, 20], vertex_values=[5.0, 5.0, 1.0])


def test_result_accessors_refuse_bad_arguments():
    p = gp.persistence(E, W)
    for bad in (-1, 3):
        with pytest.raises(ValueError, match="dimension must be 0, 1 or 2"):
            p.diagram(bad)
    with pytest.raises(ValueError, match="essential must be 'inf', 'end' or 'drop'"):
        p.diagram(0, essential="floor")
    with pytest.raises(ValueError, match="cycles were not computed"):
        p.cycles()
    with pytest.raises(ValueError, match="p must be a positive number"):
        p.total_persistence(0, p=0)
    with pytest.raises(ValueError, match="NaN"):
        p.betti(0, np.nan)
    with pytest.raises(TypeError, match="t must be a number"):
        p.betti(0, "high")
    with pytest.raises(ValueError, match="read-only"):
        p.diagram(0)[0, 0] = 1.0


def test_distance_errors():
    a = np.array([[3.0, 1.0], [2.0, -np.inf]])
    with pytest.raises(ValueError, match="give end="):
        gp.bottleneck(a, a)
    with pytest.raises(ValueError, match="invalid Wasserstein exponent p = 0.5"):
        gp.wasserstein(a, a, 0.5, end=0.0)
    with pytest.raises(ValueError, match="unknown essential policy `nearest`"):
        gp.bottleneck(a, a, essential="nearest")
    with pytest.raises(ValueError, match=r"a: point 0 has birth inf"):
        gp.bottleneck([[np.inf, 1.0]], a, end=0.0)
    with pytest.raises(ValueError, match="b: point 0 has death NaN"):
        gp.bottleneck(a, [[1.0, np.nan]], end=0.0)
    with pytest.raises(ValueError, match=r"b must have shape \(k, 2\)"):
        gp.bottleneck(a, [1.0, 2.0, 3.0], end=0.0)
    with pytest.raises(ValueError, match="lo and hi"):
        gp.diagram_density([a], 1.0, 0.0, 4, end=0.0)


def test_batch_errors_name_the_graph():
    with pytest.raises(ValueError, match="graph 1: edge 0 is a self-loop on vertex 4"):
        gp.persistence_batch([(E, W), ([[4, 4]], [1.0])])
    with pytest.raises(ValueError, match=r"graph 0: expected \(edges, weights\[, shifts\]\), got 1 items"):
        gp.persistence_batch([(E,)])
    with pytest.raises(ValueError, match="graph 0: a dict needs the keys 'edges' and 'weights'"):
        gp.persistence_batch([{"edges": E}])


def test_garbage_never_escapes_as_anything_else(rng):
    """Random malformed arguments: only ValueError and TypeError, never a panic."""
    candidates = [
        None, 3, "x", [], [[]], [[1, 2, 3]], np.zeros((2, 2)), np.zeros((2, 2), int), np.ones((3, 2), np.uint64) * (2**64 - 1),
        np.array([[0, 1]], dtype=object), {"a": 1}, np.full(2, np.nan), np.array([1e308, -1e308]), np.zeros((0,)),
    ]
    for _ in range(300):
        e, w, s = (candidates[i] for i in rng.integers(0, len(candidates), size=3))
        try:
            gp.persistence(e, w, shifts=s if rng.random() < 0.3 else None)
        except (ValueError, TypeError):
            pass
