//! Prints the README's speed table: persistence time against the time to sort the edge
//! weights alone, both measured in this one run (median of repeated runs).
//!
//! `cargo bench --bench bench_table`

mod workloads;

use graph_persistence::{persistence, persistence_batch, Boundary, Options};
use std::hint::black_box;
use std::time::Instant;

fn median_seconds(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

fn main() {
    let open = Options::default();
    let periodic = Options {
        boundary: Boundary::Periodic,
        ..Options::default()
    };
    println!("| graph | edges | persistence | ns/edge | sort of weights | ratio |");
    println!("|---|---:|---:|---:|---:|---:|");
    let row = |name: &str, g: &graph_persistence::WeightedGraph, opts: &Options, reps: usize| {
        let m = g.edges().len();
        let tp = median_seconds(reps, || {
            black_box(persistence(black_box(g), opts).unwrap());
        });
        let ts = median_seconds(reps, || {
            black_box(workloads::sort_weights(black_box(g)));
        });
        println!(
            "| {name} | {m} | {:.2} ms | {:.1} | {:.2} ms | {:.2} |",
            tp * 1e3,
            tp * 1e9 / m as f64,
            ts * 1e3,
            tp / ts
        );
    };
    for &m in &[10_000usize, 100_000, 1_000_000] {
        let g = workloads::random_graph(m / 2, m, 1);
        row(
            "random, n = m/2",
            &g,
            &open,
            if m >= 1_000_000 { 7 } else { 21 },
        );
    }
    let torus = workloads::triangulated_torus(316, 2);
    row("triangulated torus 316², open", &torus, &open, 11);
    row("triangulated torus 316², periodic", &torus, &periodic, 11);
    let rgg = workloads::random_geometric_torus(200_000, 5.0, 3);
    row("random geometric, degree 5, open", &rgg, &open, 11);
    row("random geometric, degree 5, periodic", &rgg, &periodic, 11);
    let tri = Options {
        triangles: true,
        ..Options::default()
    };
    let tri_periodic = Options {
        triangles: true,
        ..periodic
    };
    row("triangulated torus 316², triangles, open", &torus, &tri, 5);
    row(
        "triangulated torus 316², triangles, periodic",
        &torus,
        &tri_periodic,
        5,
    );

    // Batch speed-up: many small graphs, one thread against the rayon pool.
    let graphs: Vec<_> = (0..200)
        .map(|s| workloads::random_graph(5_000, 10_000, s))
        .collect();
    let serial = median_seconds(5, || {
        for g in &graphs {
            black_box(persistence(g, &open).unwrap());
        }
    });
    let batch = median_seconds(5, || {
        black_box(persistence_batch(&graphs, &open));
    });
    println!(
        "\nbatch of 200 graphs × 10⁴ edges: serial {:.1} ms, persistence_batch {:.1} ms on {} threads: speed-up {:.2}×",
        serial * 1e3,
        batch * 1e3,
        rayon::current_num_threads(),
        serial / batch
    );
}
