//! Edge lists in CSV: `source,target,weight[,shift_x,shift_y[,shift_z]]` with a header.
//!
//! [`EdgeReader`] streams the rows (the text is never held whole), validated one by one, with
//! their line numbers; [`WeightedGraph::from_csv`](crate::WeightedGraph::from_csv) builds a
//! graph on them with the ids as vertex indices. Fields may be quoted and padded with spaces;
//! a UTF-8 byte-order mark and blank lines are skipped.

use crate::graph::{Edge, GraphError, WeightedGraph, MAX_SHIFT};
use std::collections::VecDeque;
use std::io::Read;

const SHIFT_COLUMNS: [&str; 3] = ["shift_x", "shift_y", "shift_z"];

/// The largest vertex id: ids are non-negative integers that fit an `i64` (database keys).
pub const MAX_ID: u64 = i64::MAX as u64;

/// One data row of an edge list.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeRow {
    /// 1-based line on which the row starts.
    pub line: u64,
    /// The `source` id.
    pub source: u64,
    /// The `target` id (never equal to `source`: self-loops are refused).
    pub target: u64,
    /// The weight, a finite number.
    pub weight: f64,
    /// The shift columns (zeros where absent).
    pub shift: [i32; 3],
}

/// Reads the rows of a CSV edge list one at a time, each checked (field count, ids, a finite
/// weight, no self-loop, integer shifts); an error names the source, the line and the problem.
pub struct EdgeReader<R: Read> {
    csv: ::csv::Reader<Newlines<R>>,
    record: ::csv::ByteRecord,
    source_name: String,
    names: Vec<String>,
    columns: [usize; 3],
    shift_columns: Vec<usize>,
}

/// The input as the CSV parser reads it, a UTF-8 byte-order mark skipped, remembering where
/// the newlines fell: the parser's own line count skips blank lines and lags on `\r\n`, but
/// its byte offsets are exact, and these turn them into lines.
struct Newlines<R> {
    inner: R,
    /// Bytes handed to the parser so far.
    offset: u64,
    /// Offsets of the newlines read but not yet passed by a query.
    pending: VecDeque<u64>,
    /// Newlines before the last query's offset.
    passed: u64,
    /// The first read is checked for a byte-order mark.
    started: bool,
}

impl<R: Read> Read for Newlines<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let mut n = self.inner.read(buf)?;
        if !self.started {
            // Fill up to the mark's length so that a short first read cannot split it.
            while n < 3 && n < buf.len() {
                match self.inner.read(&mut buf[n..])? {
                    0 => break,
                    k => n += k,
                }
            }
            self.started = true;
            if buf[..n].starts_with(b"\xef\xbb\xbf") {
                buf.copy_within(3..n, 0);
                n -= 3;
            }
        }
        let base = self.offset;
        self.pending
            .extend(memchr::memchr_iter(b'\n', &buf[..n]).map(|i| base + i as u64));
        self.offset += n as u64;
        Ok(n)
    }
}

impl<R> Newlines<R> {
    /// 1-based line of byte `x` (offsets only grow from one query to the next).
    fn line_of(&mut self, x: u64) -> u64 {
        while self.pending.front().is_some_and(|&o| o < x) {
            self.pending.pop_front();
            self.passed += 1;
        }
        self.passed + 1
    }
}

/// ASCII spaces and tabs around a field are not part of it.
fn trim(field: &[u8]) -> &[u8] {
    let start = field
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(field.len());
    let end = field
        .iter()
        .rposition(|b| !b.is_ascii_whitespace())
        .map_or(start, |p| p + 1);
    &field[start..end]
}

/// A decimal id of at most 19 digits; `None` when it is not one or exceeds [`MAX_ID`].
fn parse_id(s: &[u8]) -> Option<u64> {
    let digits = s.strip_prefix(b"+").unwrap_or(s);
    if digits.is_empty() || digits.len() > 19 {
        return None;
    }
    let mut x: u64 = 0;
    for &b in digits {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            return None;
        }
        x = x * 10 + d as u64; // 19 digits cannot overflow u64
    }
    (x <= MAX_ID).then_some(x)
}

impl<R: Read> EdgeReader<R> {
    /// Reads the header (the first non-blank record): it must name `source`, `target` and
    /// `weight` (in any order, other columns ignored), and may name `shift_x[,shift_y[,shift_z]]`.
    pub fn new(reader: R, source_name: &str) -> Result<Self, GraphError> {
        let csv = ::csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .buffer_capacity(1 << 16)
            .from_reader(Newlines {
                inner: reader,
                offset: 0,
                pending: VecDeque::new(),
                passed: 0,
                started: false,
            });
        let mut this = EdgeReader {
            csv,
            record: ::csv::ByteRecord::new(),
            source_name: source_name.to_string(),
            names: Vec::new(),
            columns: [0; 3],
            shift_columns: Vec::new(),
        };
        let Some(line) = this.next_record()? else {
            return Err(this.error(
                1,
                "empty input: expected a header `source,target,weight`".into(),
            ));
        };
        this.names = this
            .record
            .iter()
            .map(|f| String::from_utf8_lossy(trim(f)).into_owned())
            .collect();
        let column = |name: &str| this.names.iter().position(|c| c == name);
        let mut columns = [0; 3];
        for (slot, name) in columns.iter_mut().zip(["source", "target", "weight"]) {
            *slot = column(name).ok_or_else(|| {
                this.error(
                    line,
                    format!(
                        "missing column `{name}` (header is `{}`; need source,target,weight)",
                        this.names.join(",")
                    ),
                )
            })?;
        }
        let shift_columns: Vec<usize> = SHIFT_COLUMNS.iter().map_while(|n| column(n)).collect();
        if let Some(extra) = SHIFT_COLUMNS[shift_columns.len()..]
            .iter()
            .find(|n| column(n).is_some())
        {
            return Err(this.error(
                line,
                format!("column `{extra}` given without the shift columns before it"),
            ));
        }
        this.columns = columns;
        this.shift_columns = shift_columns;
        Ok(this)
    }

    /// Number of shift columns: 0 for a graph off the torus, else its periodic dimension.
    pub fn shift_dim(&self) -> usize {
        self.shift_columns.len()
    }

    /// The source name given to [`EdgeReader::new`], as errors print it.
    pub fn source_name(&self) -> &str {
        &self.source_name
    }

    /// An error at `line` of this source.
    pub fn error(&self, line: u64, message: String) -> GraphError {
        GraphError::Csv {
            source_name: self.source_name.clone(),
            line: line as usize,
            message,
        }
    }

    /// The next non-blank record into `self.record`, with its line.
    fn next_record(&mut self) -> Result<Option<u64>, GraphError> {
        loop {
            match self.csv.read_byte_record(&mut self.record) {
                Ok(false) => return Ok(None),
                Ok(true) => {}
                Err(e) => {
                    let at = self.csv.position().byte();
                    let at = self.csv.get_mut().line_of(at);
                    let message = match e.kind() {
                        ::csv::ErrorKind::Io(io) => format!("cannot read: {io}"),
                        _ => format!("malformed CSV: {e}"),
                    };
                    return Err(self.error(at, message));
                }
            }
            // The parser stops just past the record (past its `\n`, or its `\r`): the
            // record's last byte is on the line it ends on, less the newlines it quotes.
            let end = self.csv.position().byte().saturating_sub(1);
            let quoted = self
                .record
                .as_slice()
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            let line = self.csv.get_mut().line_of(end) - quoted as u64;
            // A line of spaces is blank too (the CSV reader skips only empty ones).
            if self.record.len() == 1 && trim(&self.record[0]).is_empty() {
                continue;
            }
            return Ok(Some(line));
        }
    }

    /// The next data row, or `None` at the end of the input.
    pub fn next_row(&mut self) -> Result<Option<EdgeRow>, GraphError> {
        let Some(line) = self.next_record()? else {
            return Ok(None);
        };
        let r = &self.record;
        if r.len() != self.names.len() {
            return Err(self.error(
                line,
                format!(
                    "expected {} fields as in the header, found {}",
                    self.names.len(),
                    r.len()
                ),
            ));
        }
        let text = |c: usize| String::from_utf8_lossy(trim(&r[c])).into_owned();
        let id = |c: usize| -> Result<u64, GraphError> {
            let field = trim(&r[c]);
            parse_id(field).ok_or_else(|| {
                let s = text(c);
                let what = if s.starts_with('-') {
                    "negative vertex id"
                } else if !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()) {
                    "vertex id too large"
                } else {
                    "not a vertex id"
                };
                self.error(
                    line,
                    format!(
                        "{what} `{s}` in column `{}` (ids are integers from 0 to 2^63 - 1)",
                        self.names[c]
                    ),
                )
            })
        };
        let [cs, ct, cw] = self.columns;
        let (source, target) = (id(cs)?, id(ct)?);
        let weight: f64 = fast_float2::parse(trim(&r[cw]))
            .ok()
            .ok_or_else(|| self.error(line, format!("unparsable weight `{}`", text(cw))))?;
        if !weight.is_finite() {
            return Err(self.error(
                line,
                format!("weight `{}` is not a finite number", text(cw)),
            ));
        }
        if source == target {
            return Err(self.error(line, format!("self-loop on vertex {source}")));
        }
        let mut shift = [0i32; 3];
        for (d, &c) in self.shift_columns.iter().enumerate() {
            let s: i64 = std::str::from_utf8(trim(&r[c]))
                .ok()
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| {
                    self.error(
                        line,
                        format!(
                            "unparsable integer shift `{}` in column `{}`",
                            text(c),
                            self.names[c]
                        ),
                    )
                })?;
            if s.unsigned_abs() > MAX_SHIFT as u64 {
                return Err(self.error(
                    line,
                    format!(
                        "shift {s} in column `{}` is out of range (shifts are integers from \
                         -{MAX_SHIFT} to {MAX_SHIFT})",
                        self.names[c]
                    ),
                ));
            }
            shift[d] = s as i32;
        }
        Ok(Some(EdgeRow {
            line,
            source,
            target,
            weight,
            shift,
        }))
    }
}

/// The graph of [`WeightedGraph::from_csv`]: ids are the vertex indices.
pub(crate) fn read_edge_list<R: Read>(
    reader: R,
    source_name: &str,
    vertices: Option<usize>,
) -> Result<WeightedGraph, GraphError> {
    let mut rows = EdgeReader::new(reader, source_name)?;
    let mut edges = Vec::new();
    let mut max_id: Option<u64> = None;
    while let Some(row) = rows.next_row()? {
        let top = row.source.max(row.target);
        if let Some(n) = vertices {
            if top >= n as u64 {
                return Err(rows.error(
                    row.line,
                    format!("vertex id {top} is not below the vertex count {n}"),
                ));
            }
        }
        // Indices are at most u32::MAX - 1 (see `WeightedGraph::new`); the reader that maps
        // sparse ids to dense indices is the command line's.
        if top >= crate::graph::MAX_VERTICES as u64 {
            return Err(rows.error(
                row.line,
                format!(
                    "vertex id {top}: ids are vertex indices here, at most {}",
                    crate::graph::MAX_VERTICES - 1
                ),
            ));
        }
        max_id = Some(max_id.map_or(top, |m| m.max(top)));
        edges.push(
            Edge::new(row.source as usize, row.target as usize, row.weight).with_shift(row.shift),
        );
    }
    let n = vertices.unwrap_or(max_id.map_or(0, |m| m as usize + 1));
    if rows.shift_dim() == 0 {
        WeightedGraph::new(n, edges)
    } else {
        WeightedGraph::periodic(n, edges, rows.shift_dim())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(text: &str) -> Result<Vec<EdgeRow>, GraphError> {
        let mut r = EdgeReader::new(text.as_bytes(), "t.csv")?;
        let mut out = Vec::new();
        while let Some(row) = r.next_row()? {
            out.push(row);
        }
        Ok(out)
    }

    #[test]
    fn bom_quotes_blank_lines_and_spaces() {
        let text =
            "\u{feff}\"source\", target ,weight\n\n\"0\",\" 3000000000 \",1.5\n   \n2,1,\"2\"\n";
        let r = rows(text).unwrap();
        assert_eq!(r.len(), 2);
        assert_eq!((r[0].line, r[0].source, r[0].target), (3, 0, 3_000_000_000));
        assert_eq!((r[1].line, r[1].weight), (5, 2.0));
        let crlf =
            "source,target,weight,note\r\n\r\n0,1,1,\"two\r\nlines\"\r\n2,3,1,x\r\n\r\n4,5,1,y";
        let lines: Vec<u64> = rows(crlf).unwrap().iter().map(|r| r.line).collect();
        assert_eq!(lines, [3, 5, 7]);
        let err = rows("source,target,weight\n\n0,1,1\n1,1,1\n").unwrap_err();
        assert!(err.to_string().contains("line 4: self-loop"), "{err}");
    }

    #[test]
    fn ids_up_to_i64_max_and_no_further() {
        let ok = rows("source,target,weight\n0,9223372036854775807,1\n").unwrap();
        assert_eq!(ok[0].target, MAX_ID);
        let err = rows("source,target,weight\n0,9223372036854775808,1\n").unwrap_err();
        assert!(
            err.to_string().contains("line 2: vertex id too large"),
            "{err}"
        );
        let err = rows("source,target,weight\n0,1e3,1\n").unwrap_err();
        assert!(err.to_string().contains("not a vertex id `1e3`"), "{err}");
    }

    /// Found by fuzzing (apps/fuzz): a shift of `i32::MIN` reached the filtration, whose
    /// negations and sums of shifts then overflowed.
    #[test]
    fn shifts_beyond_the_bound_are_refused_with_their_line() {
        let err = rows("source,target,weight,shift_x,shift_y\n0,4,0,4,-2147483648\n").unwrap_err();
        assert!(
            err.to_string().contains(
                "t.csv, line 2: shift -2147483648 in column `shift_y` is out of range (shifts \
                 are integers from -1048576 to 1048576)"
            ),
            "{err}"
        );
        let ok = rows("source,target,weight,shift_x\n0,1,1,-1048576\n1,2,1,1048576\n").unwrap();
        assert_eq!((ok[0].shift[0], ok[1].shift[0]), (-MAX_SHIFT, MAX_SHIFT));
        let err = rows("source,target,weight,shift_x\n0,1,1,1048577\n").unwrap_err();
        assert!(err.to_string().contains("line 2: shift 1048577"), "{err}");
    }

    #[test]
    fn from_csv_refuses_ids_beyond_indices() {
        let err =
            WeightedGraph::from_csv(&b"source,target,weight\n0,4294967296,1\n"[..], "g", None)
                .unwrap_err();
        assert!(
            err.to_string().contains("g, line 2: vertex id 4294967296"),
            "{err}"
        );
    }
}
