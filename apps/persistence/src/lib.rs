//! The readers and writers of the `persistence` command, as a library so that other code
//! (the fuzzing harness of `apps/fuzz`) calls exactly what the binary does: the edge CSV
//! reader ([`input`]), the diagram-file reader of `distance` ([`diagram_file`]) and the JSON
//! writer ([`output`]).

pub mod diagram_file;
pub mod input;
pub mod output;
