"""Persistent homology (β0, β1) of weighted networks, numpy in and numpy out.

The computation is the Rust library ``graph-persistence``; this package hands it numpy arrays
and gives numpy arrays back::

    import numpy as np
    import graph_persistence as gp

    edges = np.array([[0, 1], [2, 3], [1, 2], [0, 2]])
    weights = np.array([5.0, 4.0, 2.0, 1.5])
    p = gp.persistence(edges, weights)        # superlevel: strongest edges first
    p.diagram(0)     # [[4., 2.], [5., -inf]]: essential classes die at -inf
    p.diagram(1)     # [[1.5, -inf]]
    p.total_persistence(0)                    # 7.0, essential classes closed at p.end = 0

Conventions against GUDHI: see ``Persistence.gudhi_intervals`` and the README.
"""

from __future__ import annotations

import json
from typing import Any, Iterable, List, NamedTuple, Optional, Sequence

import numpy as np

from ._native import (
    Persistence,
    __version__,
    bottleneck,
    linear_grid,
    persistence,
    persistence_batch,
    wasserstein,
)
from ._native import diagram_density as _diagram_density

__all__ = [
    "Density",
    "Persistence",
    "__version__",
    "bottleneck",
    "diagram_density",
    "diagrams_from_json",
    "from_networkx",
    "from_pandas",
    "from_scipy",
    "linear_grid",
    "persistence",
    "persistence_batch",
    "wasserstein",
]

_SHIFT_COLUMNS = ("shift_x", "shift_y", "shift_z")


class Density(NamedTuple):
    """The superposed-diagram histogram of ``diagram_density``."""

    counts: np.ndarray
    """(bins, bins) mean points per diagram: birth bin along rows, death bin along columns."""
    edges: np.ndarray
    """The bins + 1 bin edges, the same along birth and death."""
    outside: int
    """Points that fell outside [lo, hi] in birth or death."""


def diagram_density(
    diagrams: Iterable[Any], lo: float, hi: float, bins: int, *, end: Optional[float] = None
) -> Density:
    """Histogram of many diagrams' points on a bins × bins grid over [lo, hi]².

    Each diagram is a (k, 2) array of (birth, death) rows; an essential point (death ±inf) is
    placed at death = ``end``, which is then required.
    """
    counts, edges, outside = _diagram_density(list(diagrams), lo, hi, bins, end=end)
    return Density(counts, edges, outside)


def from_networkx(
    graph: Any,
    weight: str = "weight",
    *,
    shift: Optional[str] = None,
    value: Optional[str] = None,
    **options: Any,
) -> Persistence:
    """Persistence of a networkx graph (``Graph``, ``MultiGraph``; directions are ignored).

    ``weight`` names the edge attribute holding each edge's filtration value; ``shift`` an
    optional edge attribute holding its lattice shift (a tuple of 1 to 3 integers; edges without
    it have shift zero), which makes the graph periodic; ``value`` an optional node attribute
    giving every node the value at which it enters (otherwise a node enters with its first edge
    and an isolated node never does). ``options`` are those of ``persistence()``.

    Integer node labels are the vertex ids of the result; other labels are replaced by their
    position in ``list(graph.nodes)`` (``vertex_ids`` are then positions, and error messages
    name the labels where they can).
    """
    nodes = list(graph.nodes)
    integer = all(isinstance(n, (int, np.integer)) and not isinstance(n, bool) for n in nodes)
    position = None if integer else {n: k for k, n in enumerate(nodes)}
    rows: List[Sequence[int]] = []
    weights: List[float] = []
    shifts: List[Sequence[int]] = []
    for k, (u, v, data) in enumerate(graph.edges(data=True)):
        if u == v:
            raise ValueError(f"edge {k} is a self-loop on vertex {u!r}")
        if weight not in data:
            raise ValueError(f"edge {k} ({u!r}, {v!r}) has no {weight!r} attribute")
        weights.append(data[weight])
        rows.append((u, v) if position is None else (position[u], position[v]))
        if shift is not None:
            shifts.append(tuple(data.get(shift, ())))
    edges = np.array(rows, dtype=np.int64).reshape(-1, 2)
    ids = np.array(nodes if position is None else range(len(nodes)), dtype=np.int64)
    shift_array = None
    if shift is not None:
        d = max((len(s) for s in shifts), default=0)
        if not 1 <= d <= 3:
            raise ValueError(f"shift attribute {shift!r}: shifts need 1 to 3 components, got {d}")
        shift_array = np.zeros((len(shifts), d), dtype=np.int64)
        for k, s in enumerate(shifts):
            shift_array[k, : len(s)] = s
    values = None
    if value is not None:
        missing = [n for n in nodes if value not in graph.nodes[n]]
        if missing:
            raise ValueError(f"vertex {missing[0]!r} has no {value!r} attribute")
        values = np.array([graph.nodes[n][value] for n in nodes], dtype=np.float64)
    return persistence(
        edges,
        np.array(weights, dtype=np.float64),
        shifts=shift_array,
        vertices=ids,
        vertex_values=values,
        **options,
    )


def from_scipy(matrix: Any, *, entries: str = "upper", **options: Any) -> Persistence:
    """Persistence of a graph given as a square scipy.sparse matrix (or array) of weights.

    ``entries="upper"``: every stored entry above the diagonal is an edge (a symmetric
    adjacency matrix gives each edge once; the diagonal and below are ignored).
    ``entries="coo"``: every stored entry is an edge ``(row, col)``, repeats are parallel
    edges and a diagonal entry is a self-loop error. Stored zeros are edges of weight 0.
    Vertices are the rows 0..n-1 (isolated ones never enter). ``options`` are those of
    ``persistence()``.
    """
    import scipy.sparse

    coo = scipy.sparse.coo_matrix(matrix)
    n, n_cols = coo.shape
    if n != n_cols:
        raise ValueError(f"the matrix must be square (one row and column per vertex), got shape {coo.shape}")
    row, col, data = coo.row, coo.col, coo.data
    if entries == "upper":
        keep = row < col
        row, col, data = row[keep], col[keep], data[keep]
    elif entries != "coo":
        raise ValueError(f"entries must be 'upper' or 'coo', got {entries!r}")
    edges = np.stack([row, col], axis=1)
    return persistence(edges, data, vertices=np.arange(n, dtype=edges.dtype), **options)


def from_pandas(
    frame: Any,
    *,
    source: str = "source",
    target: str = "target",
    weight: str = "weight",
    shifts: Optional[Sequence[str]] = None,
    **options: Any,
) -> Persistence:
    """Persistence of an edge list held by a pandas DataFrame, one row per edge.

    The columns ``source``, ``target`` (integer vertex ids) and ``weight``, and when present
    ``shift_x, shift_y[, shift_z]`` (integer lattice shifts: the graph is then periodic), or the
    shift columns named by ``shifts`` (for instance ``["sx", "sy"]``). Edge k is the k-th row,
    whatever the index. ``options`` are those of ``persistence()``.
    """
    columns = list(frame.columns)

    def column(name: str) -> np.ndarray:
        if name not in columns:
            raise ValueError(f"the DataFrame has no column {name!r} (it has {columns})")
        series = frame[name]
        missing = np.flatnonzero(series.isna().to_numpy())
        if missing.size and name != weight:
            raise ValueError(f"edge {missing[0]} has no {name} (a missing value)")
        # pandas' nullable dtypes (Int64, Float64, ...) hold a numpy dtype for their values.
        numpy_dtype = getattr(series.dtype, "numpy_dtype", None)
        if numpy_dtype is not None:
            na = np.nan if numpy_dtype.kind == "f" else None
            return series.to_numpy(dtype=numpy_dtype, na_value=na)
        return series.to_numpy()

    if shifts is None:
        present = [c for c in _SHIFT_COLUMNS if c in columns]
        if present != list(_SHIFT_COLUMNS[: len(present)]):
            raise ValueError(
                f"shift columns must be shift_x, then shift_y, then shift_z; got {present}"
            )
        shifts = present
    edges = np.stack([column(source), column(target)], axis=1) if len(frame) else np.empty((0, 2), np.int64)
    shift_array = np.stack([column(c) for c in shifts], axis=1) if shifts else None
    return persistence(edges, column(weight), shifts=shift_array, **options)


def diagrams_from_json(text: str) -> List[np.ndarray]:
    """The diagrams of a JSON document in the layout of ``persistence diagram`` (the command
    line) and ``Persistence.to_json()``, as (k, 2) arrays in this package's convention: an
    essential point (``"death": null``) dies at -inf under superlevel, +inf under sublevel.
    """
    doc = json.loads(text)
    far = -np.inf if doc.get("order", "superlevel") == "superlevel" else np.inf
    out = []
    for d in sorted(doc["diagrams"], key=lambda d: d["dimension"]):
        rows = [(p["birth"], far if p["death"] is None else p["death"]) for p in d["pairs"]]
        out.append(np.array(rows, dtype=np.float64).reshape(-1, 2))
    return out
