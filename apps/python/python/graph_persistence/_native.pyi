"""Type stubs of the compiled module (src/python.rs)."""

from typing import Any, Iterable, List, Literal, Optional, Tuple, overload

import numpy as np
import numpy.typing as npt

__version__: str

Order = Literal["superlevel", "sublevel"]
BoundaryName = Literal["open", "periodic"]
EssentialPolicy = Literal["floor", "match"]

class Persistence:
    """Persistence diagrams of one graph and the counts that explain them."""

    @property
    def order(self) -> Order: ...
    @property
    def boundary(self) -> BoundaryName: ...
    @property
    def end(self) -> float:
        """Where total persistence closes essential classes: the floor (superlevel), the
        ceiling, or the last value entered when the ceiling is infinite (sublevel)."""
    @property
    def vertices(self) -> int:
        """Number of vertices: distinct ids of the edges, or the ``vertices`` given."""
    @property
    def edges(self) -> int:
        """Edges in the complex."""
    @property
    def excluded_edges(self) -> int:
        """Edges beyond the floor (or ceiling)."""
    @property
    def cut_edges(self) -> int:
        """Edges left out by the open boundary (non-zero shift)."""
    @property
    def triangles(self) -> int:
        """Filled triangles (``triangles=True``)."""
    @property
    def vertex_ids(self) -> np.ndarray:
        """The input's ids by internal vertex index, ascending, in the dtype of ``edges``."""
    @property
    def diagrams(self) -> List[npt.NDArray[np.float64]]:
        """Read-only (k, 2) arrays by dimension: 0, 1, and 2 with triangles."""
    def diagram(
        self, dim: int, *, essential: Literal["inf", "end", "drop"] = "inf"
    ) -> npt.NDArray[np.float64]:
        """(k, 2) rows (birth, death). Essential: death -inf (superlevel) / +inf (sublevel);
        ``"end"`` closes them at ``end``; ``"drop"`` leaves them out."""
    def gudhi_intervals(self, dim: int) -> npt.NDArray[np.float64]:
        """The intervals as GUDHI's ``persistence_intervals_in_dimension(dim)`` gives them for
        the graph filtered by -weight (superlevel: values negated) or weight (sublevel)."""
    def gudhi_persistence(self) -> List[Tuple[int, Tuple[float, float]]]:
        """All intervals as GUDHI's ``SimplexTree.persistence()`` lists them."""
    def total_persistence(self, dim: int, p: float = 1.0) -> float:
        """Σ |death - birth|^p, essential classes closed at ``end``."""
    @overload
    def betti(self, dim: int, t: float) -> int: ...
    @overload
    def betti(self, dim: int, t: npt.ArrayLike) -> npt.NDArray[np.int64]: ...
    def betti_curve(
        self, dim: int
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
        """Exact step function: β = betti[i] from thresholds[i] (inclusive) to the next."""
    @property
    def windings(self) -> Optional[npt.NDArray[np.int32]]:
        """Periodic: (k, d) winding vectors, row for row with ``diagram(1)``."""
    @property
    def winding_loops(self) -> int: ...
    @property
    def rank_thresholds(self) -> Optional[npt.NDArray[np.float64]]:
        """Periodic: threshold of first winding rank k + 1 (NaN: never)."""
    @property
    def axis_thresholds(self) -> Optional[npt.NDArray[np.float64]]:
        """Periodic: first threshold wrapping along axis k (NaN: never)."""
    def cycles(self) -> List[npt.NDArray[np.int64]]:
        """``cycles=True``: edge rows of each loop's representative closed walk."""
    def cycle_directions(self) -> List[npt.NDArray[np.int8]]:
        """``cycles=True``: +1 where the walk goes from edges[k, 0] to edges[k, 1], -1 against."""
    def death_cycles(self) -> List[Optional[npt.NDArray[np.int64]]]:
        """``cycles=True, triangles=True``: edge rows of a cycle alive just before death."""
    def to_json(self, *, betti_grid: Optional[int] = None, pretty: bool = False) -> str:
        """The JSON ``persistence diagram`` (the command line) writes."""

def persistence(
    edges: npt.ArrayLike,
    weights: npt.ArrayLike,
    *,
    shifts: Optional[npt.ArrayLike] = None,
    order: Order = "superlevel",
    floor: Optional[float] = None,
    ceiling: Optional[float] = None,
    boundary: Optional[BoundaryName] = None,
    triangles: bool = False,
    cycles: bool = False,
    keep_zero: bool = False,
    vertices: Optional[npt.ArrayLike] = None,
    vertex_values: Optional[npt.ArrayLike] = None,
) -> Persistence: ...
def persistence_batch(
    graphs: Iterable[Any],
    *,
    order: Order = "superlevel",
    floor: Optional[float] = None,
    ceiling: Optional[float] = None,
    boundary: Optional[BoundaryName] = None,
    triangles: bool = False,
    cycles: bool = False,
    keep_zero: bool = False,
) -> List[Persistence]: ...
def bottleneck(
    a: npt.ArrayLike,
    b: npt.ArrayLike,
    *,
    end: Optional[float] = None,
    essential: EssentialPolicy = "floor",
) -> float: ...
def wasserstein(
    a: npt.ArrayLike,
    b: npt.ArrayLike,
    p: float = 1.0,
    *,
    end: Optional[float] = None,
    essential: EssentialPolicy = "floor",
) -> float: ...
def diagram_density(
    diagrams: Iterable[npt.ArrayLike],
    lo: float,
    hi: float,
    bins: int,
    *,
    end: Optional[float] = None,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], int]: ...
def linear_grid(start: float, stop: float, k: int) -> npt.NDArray[np.float64]: ...
def _library_seconds(
    edges: npt.ArrayLike, weights: npt.ArrayLike, reps: int = 5
) -> List[float]: ...
