//! Edge lists in CSV: `source,target,weight[,shift_x,shift_y[,shift_z]]` with a header.
//!
//! [`EdgeReader`] streams the rows (the text is never held whole), validated one by one, with
//! their line numbers; [`WeightedGraph::from_csv`](crate::WeightedGraph::from_csv) builds a
//! graph on them with the ids as vertex indices. Fields may be quoted and padded with spaces;
//! a UTF-8 byte-order mark and blank lines are skipped.
//!
//! Plain lines (no quote, no carriage return but the one ending a line) are split and parsed
//! here, bytes to numbers in one pass; the first line with a quote or a lone carriage return
//! hands the rest of the input to the `csv` crate, which reads quoted fields (and their
//! newlines) as the CSV standard has them. Both give the same rows and the same errors: a
//! plain line that the one-pass parse does not take as it is (spaces, a `+`, a malformed
//! number) goes through the same field checks as the `csv` crate's records.

use crate::graph::{Edge, GraphError, WeightedGraph, MAX_SHIFT};
use std::collections::VecDeque;
use std::io::{Chain, Cursor, Read};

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

/// What a column holds, for the one-pass parse of plain lines.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Role {
    Source,
    Target,
    Weight,
    Shift(usize),
    Other,
}

/// Reads the rows of a CSV edge list one at a time, each checked (field count, ids, a finite
/// weight, no self-loop, integer shifts); an error names the source, the line and the problem.
pub struct EdgeReader<R: Read> {
    input: Input<R>,
    source_name: String,
    names: Vec<String>,
    columns: [usize; 3],
    shift_columns: Vec<usize>,
    roles: Vec<Role>,
}

/// Where the records come from: plain lines, or the `csv` crate from some line on.
enum Input<R: Read> {
    Lines(Lines<R>),
    Csv(Box<CsvInput<R>>),
    /// Between the two, for a moment.
    Switching,
}

/// The `csv` crate over what the line reader had buffered and the rest of the input.
struct CsvInput<R: Read> {
    csv: ::csv::Reader<Newlines<Chain<Cursor<Vec<u8>>, R>>>,
    record: ::csv::ByteRecord,
}

/// The input in lines, read in large blocks; a UTF-8 byte-order mark skipped.
struct Lines<R> {
    inner: R,
    buf: Vec<u8>,
    /// Start of the next line in `buf`, and the end of the bytes read.
    pos: usize,
    end: usize,
    eof: bool,
    /// 1-based number of the next line.
    line: u64,
    started: bool,
}

const BLOCK: usize = 1 << 18;

impl<R: Read> Lines<R> {
    fn new(inner: R) -> Self {
        Lines {
            inner,
            buf: vec![0; BLOCK],
            pos: 0,
            end: 0,
            eof: false,
            line: 1,
            started: false,
        }
    }

    /// Reads more input behind what is buffered; false at the end of the input.
    fn fill(&mut self) -> std::io::Result<bool> {
        if self.pos > 0 {
            self.buf.copy_within(self.pos..self.end, 0);
            self.end -= self.pos;
            self.pos = 0;
        }
        if self.end == self.buf.len() {
            // A line longer than the buffer.
            self.buf.resize(2 * self.buf.len(), 0);
        }
        loop {
            match self.inner.read(&mut self.buf[self.end..]) {
                Ok(0) => {
                    self.eof = true;
                    return Ok(false);
                }
                Ok(k) => {
                    self.end += k;
                    return Ok(true);
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
    }

    /// The next line: its number, where it starts in `buf` and where its text ends (before
    /// the `\n`, and before a `\r` just ahead of it), and whether it is plain: no quote and
    /// no carriage return but that one (which the CSV standard would take as a line end).
    fn next_line(&mut self) -> std::io::Result<Option<(u64, usize, usize, bool)>> {
        if !self.started {
            while self.end < 3 && !self.eof {
                self.fill()?;
            }
            self.started = true;
            if self.buf[..self.end].starts_with(b"\xef\xbb\xbf") {
                self.pos = 3;
            }
        }
        // One search finds the line's end and anything that is not plain in it.
        let mut searched = self.pos;
        let mut plain = true;
        loop {
            let found = memchr::memchr3(b'\n', b'"', b'\r', &self.buf[searched..self.end]);
            let stop = match found.map(|i| searched + i) {
                Some(at) if self.buf[at] == b'\n' => Some(at),
                Some(at) if self.buf[at] == b'"' => {
                    plain = false;
                    searched = at + 1;
                    continue;
                }
                Some(at) if at + 1 < self.end => {
                    plain &= self.buf[at + 1] == b'\n';
                    searched = at + 1;
                    continue;
                }
                // A carriage return last in the buffer: its next byte decides.
                Some(at) => {
                    searched = at;
                    None
                }
                None => {
                    searched = self.end;
                    None
                }
            };
            if stop.is_some() || self.eof {
                let start = self.pos;
                if stop.is_none() && start == self.end {
                    return Ok(None);
                }
                let end = stop.unwrap_or(self.end);
                self.pos = stop.map_or(end, |at| at + 1);
                let text_end = if end > start && self.buf[end - 1] == b'\r' {
                    end - 1
                } else {
                    end
                };
                let line = self.line;
                self.line += 1;
                return Ok(Some((line, start, text_end, plain)));
            }
            let done = searched - self.pos;
            self.fill()?;
            searched = self.pos + done;
        }
    }
}

/// The input as the CSV parser reads it, remembering where the newlines fell: the parser's
/// own line count skips blank lines and lags on `\r\n`, but its byte offsets are exact, and
/// these turn them into lines.
struct Newlines<R> {
    inner: R,
    /// Bytes handed to the parser so far.
    offset: u64,
    /// Offsets of the newlines read but not yet passed by a query.
    pending: VecDeque<u64>,
    /// Newlines before the last query's offset (and before the first byte).
    passed: u64,
}

impl<R: Read> Read for Newlines<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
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

/// The plain line's fields.
fn split(line: &[u8]) -> Vec<&[u8]> {
    line.split(|&b| b == b',').collect()
}

/// Whether a record is blank: one field of spaces at most.
fn blank<'a>(len: usize, first: impl FnOnce() -> &'a [u8]) -> bool {
    len == 1 && trim(first()).is_empty()
}

/// Digits from `*at` up to a delimiter, as an id; `None` for anything else (the field is
/// then checked the slow way).
#[inline]
fn quick_id(line: &[u8], at: &mut usize) -> Option<u64> {
    let start = *at;
    let mut x: u64 = 0;
    let mut i = start;
    while let Some(&b) = line.get(i) {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        if i - start == 19 {
            return None;
        }
        x = x * 10 + d as u64;
        i += 1;
    }
    *at = i;
    (i > start && x <= MAX_ID).then_some(x)
}

/// An optional `-` and up to 10 digits as a shift within ±`MAX_SHIFT`.
#[inline]
fn quick_shift(line: &[u8], at: &mut usize) -> Option<i32> {
    let negative = line.get(*at) == Some(&b'-');
    let start = *at + negative as usize;
    let mut x: i64 = 0;
    let mut i = start;
    while let Some(&b) = line.get(i) {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        if i - start == 10 {
            return None;
        }
        x = x * 10 + d as i64;
        i += 1;
    }
    *at = i;
    if i == start {
        return None;
    }
    // Beyond the lattice's bound: the checked path refuses it with its line.
    let v = if negative { -x } else { x };
    (v.unsigned_abs() <= MAX_SHIFT as u64).then_some(v as i32)
}

impl<R: Read> EdgeReader<R> {
    /// Reads the header (the first non-blank record): it must name `source`, `target` and
    /// `weight` (in any order, other columns ignored), and may name `shift_x[,shift_y[,shift_z]]`.
    pub fn new(reader: R, source_name: &str) -> Result<Self, GraphError> {
        let mut this = EdgeReader {
            input: Input::Lines(Lines::new(reader)),
            source_name: source_name.to_string(),
            names: Vec::new(),
            columns: [0; 3],
            shift_columns: Vec::new(),
            roles: Vec::new(),
        };
        let Some((line, names)) = this.header()? else {
            return Err(this.error(
                1,
                "empty input: expected a header `source,target,weight`".into(),
            ));
        };
        this.names = names;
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
        // A name given twice is read from its first column (as `position` finds it); the
        // others are ignored, as any other column.
        let mut roles = vec![Role::Other; this.names.len()];
        for (&c, role) in columns
            .iter()
            .zip([Role::Source, Role::Target, Role::Weight])
        {
            roles[c] = role;
        }
        for (d, &c) in shift_columns.iter().enumerate() {
            roles[c] = Role::Shift(d);
        }
        this.roles = roles;
        this.columns = columns;
        this.shift_columns = shift_columns;
        Ok(this)
    }

    /// The first non-blank record, as column names, and its line.
    fn header(&mut self) -> Result<Option<(u64, Vec<String>)>, GraphError> {
        let names = |fields: &mut dyn Iterator<Item = &[u8]>| -> Vec<String> {
            fields
                .map(|f| String::from_utf8_lossy(trim(f)).into_owned())
                .collect()
        };
        while let Input::Lines(_) = self.input {
            let Some((line, start, stop, plain)) = self.next_line()? else {
                return Ok(None);
            };
            let Input::Lines(lines) = &self.input else {
                unreachable!("next_line keeps the line reader");
            };
            if !plain {
                self.switch_to_csv(line, start);
                break;
            }
            let fields = split(&lines.buf[start..stop]);
            if !blank(fields.len(), || fields[0]) {
                return Ok(Some((line, names(&mut fields.into_iter()))));
            }
        }
        let Some(line) = self.next_record()? else {
            return Ok(None);
        };
        let Input::Csv(c) = &self.input else {
            unreachable!("the csv crate reads from here on");
        };
        Ok(Some((line, names(&mut c.record.iter()))))
    }

    /// The next line of the line reader, with its read errors named.
    fn next_line(&mut self) -> Result<Option<(u64, usize, usize, bool)>, GraphError> {
        let Input::Lines(lines) = &mut self.input else {
            unreachable!("called on the line reader only");
        };
        let at = lines.line;
        lines
            .next_line()
            .map_err(|e| self.error(at, format!("cannot read: {e}")))
    }

    /// From line `line`, which starts at `start` in the buffer, records come from the `csv`
    /// crate.
    fn switch_to_csv(&mut self, line: u64, start: usize) {
        let Input::Lines(lines) = std::mem::replace(&mut self.input, Input::Switching) else {
            unreachable!("switching from the line reader");
        };
        let rest = lines.buf[start..lines.end].to_vec();
        let csv = ::csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .buffer_capacity(1 << 16)
            .from_reader(Newlines {
                inner: Cursor::new(rest).chain(lines.inner),
                offset: 0,
                pending: VecDeque::new(),
                passed: line - 1,
            });
        self.input = Input::Csv(Box::new(CsvInput {
            csv,
            record: ::csv::ByteRecord::new(),
        }));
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

    /// The `csv` crate's next non-blank record into its `record`, with its line.
    fn next_record(&mut self) -> Result<Option<u64>, GraphError> {
        let Input::Csv(c) = &mut self.input else {
            unreachable!("called on the csv crate only");
        };
        loop {
            match c.csv.read_byte_record(&mut c.record) {
                Ok(false) => return Ok(None),
                Ok(true) => {}
                Err(e) => {
                    let at = c.csv.position().byte();
                    let at = c.csv.get_mut().line_of(at);
                    let message = match e.kind() {
                        ::csv::ErrorKind::Io(io) => format!("cannot read: {io}"),
                        _ => format!("malformed CSV: {e}"),
                    };
                    return Err(self.error(at, message));
                }
            }
            // The parser stops just past the record (past its `\n`, or its `\r`): the
            // record's last byte is on the line it ends on, less the newlines it quotes.
            let end = c.csv.position().byte().saturating_sub(1);
            let quoted = c.record.as_slice().iter().filter(|&&b| b == b'\n').count();
            let line = c.csv.get_mut().line_of(end) - quoted as u64;
            // A line of spaces is blank too (the CSV reader skips only empty ones).
            if blank(c.record.len(), || &c.record[0]) {
                continue;
            }
            return Ok(Some(line));
        }
    }

    /// The next data row, or `None` at the end of the input.
    pub fn next_row(&mut self) -> Result<Option<EdgeRow>, GraphError> {
        while let Input::Lines(_) = self.input {
            let Some((line, start, stop, plain)) = self.next_line()? else {
                return Ok(None);
            };
            if !plain {
                self.switch_to_csv(line, start);
                break;
            }
            let Input::Lines(lines) = &self.input else {
                unreachable!("next_line keeps the line reader");
            };
            let text = &lines.buf[start..stop];
            if let Some(row) = self.quick_row(line, text) {
                return Ok(Some(row));
            }
            let fields = split(text);
            if blank(fields.len(), || fields[0]) {
                continue;
            }
            return self.row(line, fields.len(), |c| fields[c]).map(Some);
        }
        let Some(line) = self.next_record()? else {
            return Ok(None);
        };
        let Input::Csv(c) = &self.input else {
            unreachable!("the csv crate reads from here on");
        };
        self.row(line, c.record.len(), |k| &c.record[k]).map(Some)
    }

    /// A plain line parsed in one pass when every field is as a program writes it (bare
    /// digits, a number, nothing around them); `None` sends it to the field checks, which
    /// then take or refuse it.
    #[inline]
    fn quick_row(&self, line: u64, text: &[u8]) -> Option<EdgeRow> {
        let mut at = 0;
        let (mut source, mut target, mut weight) = (0, 0, 0.0);
        let mut shift = [0i32; 3];
        let last = self.roles.len().checked_sub(1)?;
        for (c, role) in self.roles.iter().enumerate() {
            match role {
                Role::Source => source = quick_id(text, &mut at)?,
                Role::Target => target = quick_id(text, &mut at)?,
                Role::Weight => {
                    let (w, used) = fast_float2::parse_partial::<f64, _>(&text[at..]).ok()?;
                    weight = w;
                    at += used;
                }
                Role::Shift(d) => shift[*d] = quick_shift(text, &mut at)?,
                Role::Other => {
                    at += memchr::memchr(b',', &text[at..]).unwrap_or(text.len() - at);
                }
            }
            if c == last {
                if at != text.len() {
                    return None;
                }
            } else if text.get(at) == Some(&b',') {
                at += 1;
            } else {
                return None;
            }
        }
        (weight.is_finite() && source != target).then_some(EdgeRow {
            line,
            source,
            target,
            weight,
            shift,
        })
    }

    /// A record of `len` fields (`field(c)` the `c`th) checked and read as a row.
    fn row<'a>(
        &self,
        line: u64,
        len: usize,
        field: impl Fn(usize) -> &'a [u8],
    ) -> Result<EdgeRow, GraphError> {
        if len != self.names.len() {
            return Err(self.error(
                line,
                format!(
                    "expected {} fields as in the header, found {}",
                    self.names.len(),
                    len
                ),
            ));
        }
        let text = |c: usize| String::from_utf8_lossy(trim(field(c))).into_owned();
        let id = |c: usize| -> Result<u64, GraphError> {
            parse_id(trim(field(c))).ok_or_else(|| {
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
        let weight: f64 = fast_float2::parse(trim(field(cw)))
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
            let s: i64 = std::str::from_utf8(trim(field(c)))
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
        Ok(EdgeRow {
            line,
            source,
            target,
            weight,
            shift,
        })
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
    /// Rows (up to the first error, whose message ends the list) of `body` under `header`.
    fn outcome(header: &str, body: &str) -> (Vec<EdgeRow>, Option<String>) {
        let text = format!("{header}\n{body}");
        let mut r = match EdgeReader::new(text.as_bytes(), "t.csv") {
            Ok(r) => r,
            Err(e) => return (Vec::new(), Some(e.to_string())),
        };
        let mut out = Vec::new();
        loop {
            match r.next_row() {
                Ok(Some(row)) => out.push(row),
                Ok(None) => return (out, None),
                Err(e) => return (out, Some(e.to_string())),
            }
        }
    }

    /// A random field of the kind named, often well formed, sometimes not.
    fn field(next: &mut impl FnMut() -> u64, kind: u8) -> String {
        let digits = |next: &mut dyn FnMut() -> u64, n: u64| -> String {
            (0..1 + next() % n)
                .map(|_| char::from(b'0' + (next() % 10) as u8))
                .collect()
        };
        let core = match (kind, next() % 16) {
            (_, 0) => String::new(),
            (_, 1) => "x".into(),
            (0, 2) => format!("+{}", digits(next, 4)),
            (0, 3) => format!("-{}", digits(next, 4)),
            (0, 4) => digits(next, 25),
            (0, 5) => "9223372036854775807".into(),
            (0, 6) => "9223372036854775808".into(),
            (0, 7) => "1e3".into(),
            (0, _) => digits(next, 3),
            (1, 2) => "inf".into(),
            (1, 3) => "-nan".into(),
            (1, 4) => format!("{}e{}", digits(next, 3), (next() % 700) as i64 - 350),
            (1, 5) => format!("-{}.{}E-{}", digits(next, 2), digits(next, 5), next() % 20),
            (1, 6) => "1.5e".into(),
            (1, 7) => format!(".{}", digits(next, 4)),
            (1, 8) => format!("{}.", digits(next, 2)),
            (1, _) => format!("{}.{}", digits(next, 2), digits(next, 17)),
            (2, 2) => format!("+{}", digits(next, 2)),
            (2, 3) => "2147483648".into(),
            (2, 4) => "-2147483648".into(),
            (2, 5) => digits(next, 12),
            (2, _) => format!("-{}", digits(next, 1)),
            _ => format!("note {}", next() % 100),
        };
        match next() % 12 {
            0 => format!(" {core}"),
            1 => format!("{core}\t"),
            _ => core,
        }
    }

    /// The one-pass parse and the `csv` crate (reached by quoting the header) agree on rows,
    /// lines and errors for random plain inputs; so does an input that switches from one to
    /// the other on a quoted line midway.
    #[test]
    fn plain_lines_read_as_the_csv_crate_reads_them() {
        let mut next = {
            let mut state = 0x9e37_79b9_7f4a_7c15u64;
            move || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                state
            }
        };
        let headers = [
            ("source,target,weight", vec![0, 0, 1]),
            ("weight,target,source,note", vec![1, 0, 0, 3]),
            ("source,target,weight,shift_x,shift_y", vec![0, 0, 1, 2, 2]),
            ("note,source,target,weight,weight", vec![3, 0, 0, 1, 1]),
        ];
        for case in 0..3000 {
            let (header, kinds) = &headers[case % headers.len()];
            let clean = case % 3 == 0; // mostly well-formed rows
            let mut body = String::new();
            let lines = 1 + next() % 12;
            for l in 0..lines {
                match next() % 20 {
                    0 => body.push_str(""),
                    1 => body.push_str("   "),
                    _ => {
                        let mut count = kinds.len();
                        if !clean && next() % 15 == 0 {
                            count = (count + 1 + (next() % 2) as usize) % (kinds.len() + 2);
                        }
                        let fields: Vec<String> = (0..count)
                            .map(|c| {
                                let kind = kinds.get(c).copied().unwrap_or(3);
                                if clean {
                                    match kind {
                                        0 => (next() % 1000).to_string(),
                                        1 => format!("{}", (next() % 100_000) as f64 / 7.0),
                                        2 => ((next() % 5) as i64 - 2).to_string(),
                                        _ => "n".into(),
                                    }
                                } else {
                                    field(&mut next, kind)
                                }
                            })
                            .collect();
                        body.push_str(&fields.join(","));
                    }
                }
                let last = l + 1 == lines;
                if !last || next() % 2 == 0 {
                    body.push_str(if next() % 4 == 0 { "\r\n" } else { "\n" });
                }
            }
            let quoted = header.replacen("source", "\"source\"", 1);
            let (fast, fast_err) = outcome(header, &body);
            let (slow, slow_err) = outcome(&quoted, &body);
            assert_eq!(fast_err, slow_err, "errors differ on\n{header}\n{body}");
            assert_eq!(fast, slow, "rows differ on\n{header}\n{body}");
            // Switching midway: a quoted copy of a row between the plain ones.
            let cut = body.find('\n').map_or(body.len(), |i| i + 1);
            let switched = format!(
                "{}\"1\",2,3{}\n{}",
                &body[..cut],
                ",0".repeat(kinds.len() - 3),
                &body[cut..]
            );
            let (a, a_err) = outcome(header, &switched);
            let (b, b_err) = outcome(&quoted, &switched);
            assert_eq!(
                (a, a_err),
                (b, b_err),
                "switch differs on\n{header}\n{switched}"
            );
        }
    }

    #[test]
    fn long_lines_and_a_bom_split_across_reads() {
        /// Hands out the input a few bytes at a time.
        struct Trickle<'a>(&'a [u8], usize);
        impl Read for Trickle<'_> {
            fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
                let n = self.1.min(buf.len()).min(self.0.len());
                buf[..n].copy_from_slice(&self.0[..n]);
                self.0 = &self.0[n..];
                Ok(n)
            }
        }
        let note = "y".repeat(3 * BLOCK);
        for end in ["\n", "\r\n"] {
            let text = format!(
                "\u{feff}source,target,weight,note{end}0,1,2.5,{note}{end}{end}1,2,0.5,z\r"
            );
            for step in [1, 2, 7, 4096, BLOCK + 1] {
                let mut r = EdgeReader::new(Trickle(text.as_bytes(), step), "t").unwrap();
                let a = r.next_row().unwrap().unwrap();
                let b = r.next_row().unwrap().unwrap();
                assert!(r.next_row().unwrap().is_none());
                let got = (a.line, a.weight, b.line, b.weight);
                assert_eq!(got, (2, 2.5, 4, 0.5), "step {step}, {end:?}");
                assert!(
                    matches!(r.input, Input::Lines(_)),
                    "plain lines all the way"
                );
            }
        }
    }
}
