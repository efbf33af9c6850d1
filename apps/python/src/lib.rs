//! Python bindings of `graph-persistence`, built by maturin into the extension module
//! `graph_persistence._native` (the package's Python half lives in `python/`).
//!
//! The checks and conversions are plain Rust (`ids`, `input`, `output`), unit-tested without
//! an interpreter; `python` holds only the PyO3 glue.

mod ids;
mod input;
mod memory;
mod output;
mod python;
