//! Prints the README's speed table: persistence time against the time to sort the edge
//! weights alone, both measured in this one run, alternately (medians of repeated runs; the
//! ratio is the median of the per-repeat ratios).
//!
//! `cargo bench --bench bench_table`

mod workloads;

use graph_persistence::{persistence, persistence_batch, Boundary, Options};
use std::hint::black_box;
use std::time::Instant;

fn median_seconds(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps).map(|_| seconds(&mut f)).collect();
    median(&mut t)
}

fn seconds(f: &mut impl FnMut()) -> f64 {
    let start = Instant::now();
    f();
    start.elapsed().as_secs_f64()
}

fn median(t: &mut [f64]) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// Medians of `a` and `b` and of their ratio, run alternately `reps` times: on a shared
/// machine the load then weighs on both alike.
fn alternated(reps: usize, mut a: impl FnMut(), mut b: impl FnMut()) -> (f64, f64, f64) {
    let (mut ta, mut tb, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..reps {
        let (x, y) = (seconds(&mut a), seconds(&mut b));
        ta.push(x);
        tb.push(y);
        ratio.push(x / y);
    }
    (median(&mut ta), median(&mut tb), median(&mut ratio))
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
        let (tp, ts, ratio) = alternated(
            reps,
            || {
                black_box(persistence(black_box(g), opts).unwrap());
            },
            || {
                black_box(workloads::sort_weights(black_box(g)));
            },
        );
        println!(
            "| {name} | {m} | {:.2} ms | {:.1} | {:.2} ms | {ratio:.2} |",
            tp * 1e3,
            tp * 1e9 / m as f64,
            ts * 1e3,
        );
    };
    for &m in &[10_000usize, 100_000, 1_000_000] {
        let g = workloads::random_graph(m / 2, m, 1);
        row(
            "random, n = m/2",
            &g,
            &open,
            if m >= 1_000_000 { 15 } else { 21 },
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
