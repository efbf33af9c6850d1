//! Writes a random edge list for measuring the command line on large inputs:
//! `cargo run --release -p persistence-cli --example random_edges -- EDGES VERTICES [SEED] > g.csv`.
//!
//! The graph of the library's benches (`benches/workloads.rs`): each edge joins two distinct
//! uniformly random vertices, weight uniform in (0, 10), printed in full precision.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::io::Write;

fn main() -> std::io::Result<()> {
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("arguments are EDGES VERTICES [SEED]"))
        .collect();
    let (m, n) = match args[..] {
        [m, n, ..] if n >= 2 => (m, n),
        _ => panic!("usage: random_edges EDGES VERTICES [SEED] (VERTICES >= 2)"),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(args.get(2).copied().unwrap_or(1));
    let mut out = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
    writeln!(out, "source,target,weight")?;
    for _ in 0..m {
        let u = rng.gen_range(0..n);
        let v = (u + rng.gen_range(1..n)) % n;
        let w: f64 = rng.gen_range(0.0..10.0);
        writeln!(out, "{u},{v},{w}")?;
    }
    out.flush()
}
