//! Errors of the simulator library (the binary wraps them with `anyhow`).

use std::path::Path;
use thiserror::Error;

/// Everything that can go wrong while configuring, running or resuming a simulation.
#[derive(Debug, Error)]
pub enum SimError {
    /// A configuration key has a value that cannot run.
    #[error("config key `{key}`: {message}")]
    Config {
        /// The offending key.
        key: String,
        /// What was wrong and what would be right.
        message: String,
    },
    /// A TOML file could not be parsed.
    #[error("TOML {path}: {message}")]
    Toml {
        /// The file (empty for in-memory text).
        path: String,
        /// The parser's message.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: String,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The box could not be built.
    #[error("box: {0}")]
    Box(#[from] graph_persistence::BoxError),
    /// No initial configuration with small enough overlaps was found.
    #[error("initial configuration: {0}")]
    Init(String),
    /// The velocity solve failed.
    #[error("velocity solve: {0}")]
    Solve(String),
    /// The dynamics produced a non-finite or runaway state.
    #[error("simulation became unstable at strain {strain}: {message}")]
    Unstable {
        /// Strain reached.
        strain: f64,
        /// What blew up.
        message: String,
    },
    /// A checkpoint is missing, truncated or corrupt.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// The checkpoint file.
        path: String,
        /// What is wrong with it.
        message: String,
    },
    /// The run directory is not in a state that allows the request.
    #[error("run directory {path}: {message}")]
    RunDir {
        /// The directory.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// Frame I/O failed.
    #[error("frames: {0}")]
    Frames(String),
    /// A figure could not be drawn or written.
    #[error("plot {path}")]
    Plot {
        /// The figure's file.
        path: String,
        /// What failed.
        #[source]
        source: crate::plot::PlotError,
    },
    /// A validation record (an earlier `validate.csv`) cannot be taken as finished points.
    #[error("validation record {path}, line {line}: {message}")]
    Record {
        /// The file.
        path: String,
        /// The line (1 is the header).
        line: usize,
        /// What is wrong.
        message: String,
    },
}

impl SimError {
    /// An I/O error at `path`.
    pub fn io(path: &Path, source: std::io::Error) -> SimError {
        SimError::Io {
            path: path.display().to_string(),
            source,
        }
    }
}

/// An error and its causes on one line, joined by ": ", as the binaries print a user error
/// (no backtrace). A cause whose text the line already holds is left out, since many messages
/// quote their cause as well as carrying it as their source.
pub fn one_line(e: &(dyn std::error::Error + 'static)) -> String {
    let mut line = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !line.contains(&text) {
            line.push_str(": ");
            line.push_str(&text);
        }
        cause = c.source();
    }
    line
}

#[cfg(test)]
mod one_line_tests {
    #[test]
    fn a_cause_the_message_already_quotes_is_not_repeated() {
        let io = std::io::Error::new(std::io::ErrorKind::PermissionDenied, "Permission denied");
        let quoted = super::SimError::io(std::path::Path::new("out/run.toml"), io);
        let line = super::one_line(&quoted);
        assert_eq!(line.matches("Permission denied").count(), 1, "{line}");
        assert!(line.contains("out/run.toml"), "{line}");
        let chained = anyhow::anyhow!("disk full").context("cannot write out/rheology.csv");
        assert_eq!(
            super::one_line(chained.as_ref()),
            "cannot write out/rheology.csv: disk full"
        );
    }
}
