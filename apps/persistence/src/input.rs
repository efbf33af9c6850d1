//! The edge CSV as a graph: sparse ids renumbered densely, line numbers kept for messages,
//! parallel edges found (and, on request, left out or refused).
//!
//! Memory scales with the edges and the ids that occur, never with the largest id: ids below
//! a bound proportional to the edge count are renumbered through a table, others through a
//! hash map.

use anyhow::{bail, Result};
use graph_persistence::{Edge, EdgeReader, Order, WeightedGraph, MAX_VERTICES};
use std::collections::hash_map::{Entry, HashMap};
use std::hash::{BuildHasherDefault, Hasher};
use std::io::Read;

/// What to do with parallel edges (same endpoints and, periodic, the same shift up to
/// reversal).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Parallel {
    /// Keep every copy: each repeat closes a loop (a multigraph).
    Keep,
    /// Keep the copy that enters the filtration first; leave the others out.
    First,
    /// Refuse the input.
    Error,
}

/// A graph read from CSV, with what the messages and the output need to name its parts.
pub struct Input {
    /// The graph on vertices `0..ids.len()`, numbered in ascending order of id.
    pub graph: WeightedGraph,
    /// Data row (0-based) of each edge of `graph`, when some rows were left out.
    pub rows: Option<Vec<u32>>,
    /// Edges that repeat an earlier-listed one.
    pub parallel_edges: usize,
    /// The first repeat, for messages.
    pub first_parallel: Option<Repeat>,
}

/// A parallel edge as the messages name it: by lines and ids.
#[derive(Clone, Copy, Debug)]
pub struct Repeat {
    /// Line of the repeat.
    pub line: u64,
    /// Line of the copy it repeats.
    pub earlier_line: u64,
    /// Its endpoints' ids.
    pub ids: (u64, u64),
}

/// Line of every data row, stored as the rows where the numbering jumps (blank lines,
/// multi-line quoted fields): nothing per row for a plain file.
#[derive(Default)]
struct Lines {
    jumps: Vec<(usize, u64)>,
}

impl Lines {
    fn push(&mut self, row: usize, line: u64) {
        if self
            .jumps
            .last()
            .is_none_or(|&(r, l)| l + (row - r) as u64 != line)
        {
            self.jumps.push((row, line));
        }
    }

    fn line(&self, row: usize) -> u64 {
        let k = self.jumps.partition_point(|&(r, _)| r <= row);
        let (r, l) = self.jumps[k.saturating_sub(1)];
        l + (row - r) as u64
    }
}

/// SplitMix64's finaliser: ids from a database are often multiples of a stride, so every bit
/// of the id must reach the low bits the table indexes by.
#[derive(Default)]
struct IdHasher(u64);

impl Hasher for IdHasher {
    fn finish(&self) -> u64 {
        let mut z = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 << 8) | b as u64;
        }
    }

    fn write_u64(&mut self, x: u64) {
        self.0 = x;
    }
}

/// Reads the edge list. `vertices` declares the vertex set `0..N` (ids must be below it);
/// `order` decides which copy of a parallel edge enters first.
pub fn read<R: Read>(
    reader: R,
    name: &str,
    vertices: Option<u64>,
    parallel: Parallel,
    order: Order,
) -> Result<Input> {
    let mut reader = EdgeReader::new(reader, name)?;
    let mut edges: Vec<Edge> = Vec::new();
    let mut lines = Lines::default();
    let mut max_id = 0u64;
    while let Some(row) = reader.next_row()? {
        let top = row.source.max(row.target);
        if let Some(n) = vertices {
            if top >= n {
                bail!(
                    "{name}, line {}: vertex id {top} is not below --vertices {n}",
                    row.line
                );
            }
        }
        if edges.len() == MAX_VERTICES {
            bail!(
                "{name}, line {}: more than {MAX_VERTICES} edges, the most a graph can index",
                row.line
            );
        }
        let (Ok(u), Ok(v)) = (usize::try_from(row.source), usize::try_from(row.target)) else {
            bail!(
                "{name}, line {}: vertex id {top} does not fit this platform's usize",
                row.line
            );
        };
        max_id = max_id.max(top);
        lines.push(edges.len(), row.line);
        edges.push(Edge::new(u, v, row.weight).with_shift(row.shift));
    }
    let shift_dim = reader.shift_dim();
    let Some(ids) = renumber(&mut edges, max_id) else {
        bail!("{name}: more than {MAX_VERTICES} distinct vertex ids, the most a graph can index");
    };
    let found = find_parallel(&edges, ids.len(), order);
    let first = found.first.map(|(row, earlier)| Repeat {
        line: lines.line(row),
        earlier_line: lines.line(earlier),
        ids: (ids[edges[row].u], ids[edges[row].v]),
    });
    if let (Parallel::Error, Some(r)) = (parallel, first) {
        bail!(
            "{name}, line {}: edge {}-{} repeats line {} (--parallel error refuses parallel edges)",
            r.line,
            r.ids.0,
            r.ids.1,
            r.earlier_line
        );
    }
    let mut rows = None;
    if parallel == Parallel::First && !found.later.is_empty() {
        let mut left_out = found.later;
        left_out.sort_unstable();
        let mut kept = Vec::with_capacity(edges.len() - left_out.len());
        let mut next = left_out.iter().peekable();
        let mut row = 0u32;
        edges.retain(|_| {
            let this = row;
            row += 1;
            if next.peek() == Some(&&this) {
                next.next();
                false
            } else {
                kept.push(this);
                true
            }
        });
        rows = Some(kept);
    }
    let n = ids.len();
    let graph = if shift_dim == 0 {
        WeightedGraph::new(n, edges)?
    } else {
        WeightedGraph::periodic(n, edges, shift_dim)?
    };
    // The ids only ever named vertices in messages: the JSON names edges by data rows.
    drop(ids);
    Ok(Input {
        graph,
        rows,
        parallel_edges: found.count,
        first_parallel: first,
    })
}

/// Renumbers the raw ids in `edges` as `0..` in ascending order of id; returns the ids,
/// or `None` when there are more than a graph can index.
fn renumber(edges: &mut [Edge], max_id: u64) -> Option<Vec<u64>> {
    // A table costs 4 bytes per id up to the largest: used while that is at most 8 per edge.
    let table_len = 2 * edges.len() as u64 + 65_536;
    if max_id < table_len {
        return renumber_through_table(edges, max_id as usize);
    }
    let mut ids: Vec<u64> = Vec::new();
    // Index u32::MAX stays free: the table's mark of an id not seen yet.
    let fresh = |ids: &mut Vec<u64>, id: usize| {
        (ids.len() < MAX_VERTICES).then(|| {
            ids.push(id as u64);
            (ids.len() - 1) as u32
        })
    };
    let mut map: HashMap<u64, u32, BuildHasherDefault<IdHasher>> = HashMap::default();
    for e in edges.iter_mut() {
        for end in [&mut e.u, &mut e.v] {
            let index = match map.entry(*end as u64) {
                Entry::Occupied(o) => *o.get(),
                Entry::Vacant(v) => *v.insert(fresh(&mut ids, *end)?),
            };
            *end = index as usize;
        }
    }
    // Ascending ids: dense 0-based ids keep their numbers, and any two inputs naming the same
    // vertices (this command, the Python package) build the same union-find and forest.
    let mut order: Vec<u32> = (0..ids.len() as u32).collect();
    order.sort_unstable_by_key(|&k| ids[k as usize]);
    let mut rank = vec![0u32; ids.len()];
    for (new, &old) in order.iter().enumerate() {
        rank[old as usize] = new as u32;
    }
    for e in edges.iter_mut() {
        e.u = rank[e.u] as usize;
        e.v = rank[e.v] as usize;
    }
    let mut ids: Vec<u64> = order.iter().map(|&k| ids[k as usize]).collect();
    ids.shrink_to_fit();
    Some(ids)
}

/// [`renumber`] for ids up to `max_id` (a few per edge at most): the ids that occur are
/// marked in a table indexed by id, which read in order numbers them ascending without a
/// sort. Ids `0..n` all present stay as they are.
fn renumber_through_table(edges: &mut [Edge], max_id: usize) -> Option<Vec<u64>> {
    const UNSEEN: u32 = u32::MAX;
    let mut table = vec![UNSEEN; max_id + 1];
    for e in edges.iter() {
        table[e.u] = 0;
        table[e.v] = 0;
    }
    let mut ids = Vec::new();
    for (id, slot) in table.iter_mut().enumerate() {
        if *slot != UNSEEN {
            if ids.len() == MAX_VERTICES {
                return None;
            }
            *slot = ids.len() as u32;
            ids.push(id as u64);
        }
    }
    if ids.len() != table.len() {
        for e in edges.iter_mut() {
            e.u = table[e.u] as usize;
            e.v = table[e.v] as usize;
        }
    }
    Some(ids)
}

/// Parallel edges of a graph on `n` dense vertices.
struct Found {
    /// Edges repeating an earlier-listed one.
    count: usize,
    /// The first repeat in row order, and the earliest row it repeats.
    first: Option<(usize, usize)>,
    /// Every copy but the one entering the filtration first (input order breaks ties).
    later: Vec<u32>,
}

/// Groups the edges by their smaller endpoint (a counting sort, linear), each entry packed as
/// `(larger endpoint, row)` so that a group sorts without looking at the edges; only rows that
/// share both endpoints are then compared by shift (seen from the smaller end).
fn find_parallel(edges: &[Edge], n: usize, order: Order) -> Found {
    let mut start = vec![0u32; n + 1];
    for e in edges {
        start[e.u.min(e.v) + 1] += 1;
    }
    for x in 0..n {
        start[x + 1] += start[x];
    }
    let mut fill = start.clone();
    let mut by_low = vec![0u64; edges.len()];
    for (k, e) in edges.iter().enumerate() {
        let x = e.u.min(e.v);
        by_low[fill[x] as usize] = ((e.u.max(e.v) as u64) << 32) | k as u64;
        fill[x] += 1;
    }
    drop(fill);
    let shift = |k: u32| {
        let e = &edges[k as usize];
        if e.u < e.v {
            e.shift
        } else {
            [-e.shift[0], -e.shift[1], -e.shift[2]]
        }
    };
    let sign = match order {
        Order::Superlevel => -1.0,
        Order::Sublevel => 1.0,
    };
    let mut found = Found {
        count: 0,
        first: None,
        later: Vec::new(),
    };
    let mut run: Vec<u32> = Vec::new();
    for x in 0..n {
        let group = &mut by_low[start[x] as usize..start[x + 1] as usize];
        if group.len() < 2 {
            continue;
        }
        // Most groups hold a few edges: an insertion sort beats the general sort's setup.
        if group.len() <= 16 {
            for i in 1..group.len() {
                let mut j = i;
                while j > 0 && group[j - 1] > group[j] {
                    group.swap(j - 1, j);
                    j -= 1;
                }
            }
        } else {
            group.sort_unstable();
        }
        for same_ends in group.chunk_by(|a, b| a >> 32 == b >> 32) {
            if same_ends.len() < 2 {
                continue;
            }
            // Rows in input order; sorted by shift (stable), copies of one edge are adjacent.
            run.clear();
            run.extend(same_ends.iter().map(|&p| p as u32));
            run.sort_by_key(|&k| shift(k));
            for copies in run.chunk_by(|&a, &b| shift(a) == shift(b)) {
                if copies.len() < 2 {
                    continue;
                }
                found.count += copies.len() - 1;
                let (earliest, repeat) = (copies[0] as usize, copies[1] as usize);
                if found.first.is_none_or(|(r, _)| repeat < r) {
                    found.first = Some((repeat, earliest));
                }
                // The filtration takes keys sign·w in ascending order, ties by row.
                let keep = *copies
                    .iter()
                    .min_by(|&&a, &&b| {
                        let (wa, wb) = (edges[a as usize].weight, edges[b as usize].weight);
                        (sign * wa).total_cmp(&(sign * wb)).then(a.cmp(&b))
                    })
                    .expect("a run has copies");
                found.later.extend(copies.iter().filter(|&&k| k != keep));
            }
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_table_follows_jumps() {
        let mut l = Lines::default();
        for (row, line) in [(0, 2), (1, 3), (2, 5), (3, 6), (4, 9)] {
            l.push(row, line);
        }
        assert_eq!(l.jumps.len(), 3);
        let lines: Vec<u64> = (0..5).map(|r| l.line(r)).collect();
        assert_eq!(lines, [2, 3, 5, 6, 9]);
    }

    #[test]
    fn sparse_ids_through_the_map_and_dense_through_the_table() {
        let mut sparse = vec![
            Edge::new(7, 3_000_000_000, 1.0),
            Edge::new(3_000_000_000, 9, 1.0),
        ];
        assert_eq!(
            renumber(&mut sparse, 3_000_000_000).unwrap(),
            [7, 9, 3_000_000_000]
        );
        assert_eq!((sparse[1].u, sparse[1].v), (2, 1));
        let mut dense = vec![Edge::new(4, 2, 1.0), Edge::new(2, 0, 1.0)];
        assert_eq!(renumber(&mut dense, 4).unwrap(), [0, 2, 4]);
        assert_eq!((dense[1].u, dense[1].v), (1, 0));
    }

    /// Found by fuzzing (apps/fuzz): `-shift` of `i32::MIN` overflowed in `find_parallel`,
    /// and such shifts in the filtration's sums; the reader now refuses them with their line.
    #[test]
    fn a_shift_of_i32_min_is_refused_with_its_line() {
        let csv = "source,target,weight,shift_x\n8,2,3,0\n9000000076,8,0,-2147483648\n";
        let err = read(
            csv.as_bytes(),
            "f.csv",
            None,
            Parallel::Keep,
            Order::Superlevel,
        )
        .err()
        .expect("refused");
        assert!(
            err.to_string()
                .contains("f.csv, line 3: shift -2147483648 in column `shift_x` is out of range"),
            "{err}"
        );
    }

    #[test]
    fn parallel_edges_up_to_reversal_and_shift() {
        let edges = [
            Edge::new(0, 1, 1.0),
            Edge::new(1, 0, 3.0),                        // repeats 0 reversed
            Edge::new(0, 1, 2.0).with_shift([1, 0, 0]),  // another image: not parallel
            Edge::new(1, 0, 2.0).with_shift([-1, 0, 0]), // repeats 2 reversed
            Edge::new(1, 2, 1.0),
        ];
        let f = find_parallel(&edges, 3, Order::Superlevel);
        assert_eq!(f.count, 2);
        assert_eq!(f.first, Some((1, 0)));
        let mut later = f.later.clone();
        later.sort_unstable();
        assert_eq!(later, [0, 3], "the heavier copy enters first; ties by row");
        let f = find_parallel(&edges, 3, Order::Sublevel);
        let mut later = f.later;
        later.sort_unstable();
        assert_eq!(later, [1, 3]);
    }
}
