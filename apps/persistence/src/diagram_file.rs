//! The diagram files that `persistence distance` reads: the JSON of `persistence diagram`, of
//! which only the order, the boundary, the end and the points are kept.

use anyhow::{bail, Context, Result};
use graph_persistence::{Boundary, Diagram, Order, PersistencePair};
use serde::Deserialize;
use std::io::{BufReader, Read};
use std::path::Path;

/// What `distance` needs of a diagram file; other keys (cycles, curves) are skipped.
#[derive(Deserialize)]
struct DiagramFile {
    order: Order,
    boundary: Boundary,
    end: f64,
    diagrams: Vec<PointsFile>,
}

#[derive(Deserialize)]
struct PointsFile {
    dimension: usize,
    pairs: Vec<PointFile>,
}

#[derive(Deserialize)]
struct PointFile {
    birth: f64,
    death: Option<f64>,
}

/// One dimension of a diagram file, with the file's order, boundary and end.
pub struct ReadDiagram {
    /// The filtration order the file was computed in.
    pub order: Order,
    /// Its boundary convention.
    pub boundary: Boundary,
    /// Where its filtration ends (essential points are closed there under `floor`).
    pub end: f64,
    /// The points of the requested dimension.
    pub diagram: Diagram,
}

/// Reads dimension `dimension` of the diagram file at `path`.
pub fn read_diagram(path: &Path, dimension: usize) -> Result<ReadDiagram> {
    let name = path.display().to_string();
    let file = std::fs::File::open(path).with_context(|| format!("cannot read {name}"))?;
    // Streamed: a file with cycles can be gigabytes, and only the points are kept.
    read_diagram_from(BufReader::with_capacity(1 << 20, file), &name, dimension)
}

/// [`read_diagram`] on any reader; `name` is the file as messages name it.
pub fn read_diagram_from<R: Read>(reader: R, name: &str, dimension: usize) -> Result<ReadDiagram> {
    let out: DiagramFile = serde_json::from_reader(reader).with_context(|| {
        format!("{name} is not a diagram file written by `persistence diagram`")
    })?;
    let Some(d) = out.diagrams.into_iter().find(|d| d.dimension == dimension) else {
        bail!("{name} has no diagram of dimension {dimension}");
    };
    Ok(ReadDiagram {
        order: out.order,
        boundary: out.boundary,
        end: out.end,
        diagram: Diagram {
            dimension,
            pairs: d
                .pairs
                .iter()
                .map(|q| PersistencePair::new(q.birth, q.death))
                .collect(),
        },
    })
}

/// The diagram with its essential points closed at `end`.
pub fn close_at(mut d: Diagram, end: f64) -> Diagram {
    for p in &mut d.pairs {
        p.close_at(end);
    }
    d
}
