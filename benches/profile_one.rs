//! Runs one large persistence computation repeatedly, for profilers:
//! `cargo bench --bench profile_one -- [edges] [reps] [open|periodic|triangles]`.

mod workloads;

use graph_persistence::{persistence, Boundary, Options};

fn main() {
    // Positional arguments only (`cargo bench` adds a `--bench` flag).
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let m: usize = args
        .first()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let reps: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10);
    let mode = args.get(2).map(String::as_str).unwrap_or("open");
    let (g, opts) = match mode {
        "periodic" => (
            workloads::triangulated_torus((m as f64 / 3.0).sqrt() as usize, 2),
            Options {
                boundary: Boundary::Periodic,
                ..Options::default()
            },
        ),
        "triangles" => (
            workloads::triangulated_torus((m as f64 / 3.0).sqrt() as usize, 2),
            Options {
                triangles: true,
                ..Options::default()
            },
        ),
        "torus-open" => (
            workloads::triangulated_torus((m as f64 / 3.0).sqrt() as usize, 2),
            Options::default(),
        ),
        _ => (workloads::random_graph(m / 2, m, 1), Options::default()),
    };
    let start = std::time::Instant::now();
    let mut total = 0.0;
    for _ in 0..reps {
        total += persistence(&g, &opts).unwrap().total_persistence(0);
    }
    eprintln!(
        "{mode}: {:.2} ms per run (τ0 sum {total:.3})",
        start.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
}
