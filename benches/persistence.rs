//! Criterion benchmarks of the library. The README's table comes from
//! `cargo bench --bench bench_table`, which measures persistence against the sort of
//! the edge weights alone in one run; this bench gives the same workloads with criterion's
//! statistics: `cargo bench -p graph-persistence`.

mod workloads;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use graph_persistence::{persistence, persistence_batch, Boundary, EdgeReader, Options};
use std::hint::black_box;

fn random_graphs(c: &mut Criterion) {
    let mut group = c.benchmark_group("random");
    group.sample_size(10);
    for &m in &[10_000usize, 100_000, 1_000_000] {
        let g = workloads::random_graph(m / 2, m, 1);
        group.throughput(Throughput::Elements(m as u64));
        group.bench_with_input(BenchmarkId::new("persistence", m), &g, |b, g| {
            b.iter(|| persistence(black_box(g), &Options::default()).unwrap())
        });
        group.bench_with_input(BenchmarkId::new("sort_weights", m), &g, |b, g| {
            b.iter(|| workloads::sort_weights(black_box(g)))
        });
    }
    group.finish();
}

fn contact_like(c: &mut Criterion) {
    let mut group = c.benchmark_group("triangulated_torus_316");
    group.sample_size(10);
    let g = workloads::triangulated_torus(316, 2);
    group.throughput(Throughput::Elements(g.edges().len() as u64));
    let periodic = Options {
        boundary: Boundary::Periodic,
        ..Options::default()
    };
    let cases = [
        ("open", Options::default()),
        ("periodic", periodic),
        (
            "triangles_open",
            Options {
                triangles: true,
                ..Options::default()
            },
        ),
        (
            "triangles_periodic",
            Options {
                triangles: true,
                ..periodic
            },
        ),
    ];
    for (name, opts) in cases {
        group.bench_function(name, |b| {
            b.iter(|| persistence(black_box(&g), &opts).unwrap())
        });
    }
    group.bench_function("sort_weights", |b| {
        b.iter(|| workloads::sort_weights(black_box(&g)))
    });
    group.finish();
}

fn batch(c: &mut Criterion) {
    let mut group = c.benchmark_group("batch_200x10k");
    group.sample_size(10);
    let graphs: Vec<_> = (0..200)
        .map(|s| workloads::random_graph(5_000, 10_000, s))
        .collect();
    group.bench_function("serial", |b| {
        b.iter(|| {
            for g in &graphs {
                black_box(persistence(g, &Options::default()).unwrap());
            }
        })
    });
    group.bench_function("persistence_batch", |b| {
        b.iter(|| persistence_batch(black_box(&graphs), &Options::default()))
    });
    group.finish();
}

/// Reading the edge CSV (what the command line does before the filtration), against the
/// persistence of the same graph in the same run.
fn csv_read(c: &mut Criterion) {
    let mut group = c.benchmark_group("csv_1e6");
    group.sample_size(10);
    let g = workloads::random_graph(500_000, 1_000_000, 1);
    let mut text = String::from("source,target,weight\n");
    for e in g.edges() {
        text.push_str(&format!("{},{},{}\n", e.u, e.v, e.weight));
    }
    group.throughput(Throughput::Elements(g.edges().len() as u64));
    group.bench_function("read_rows", |b| {
        b.iter(|| {
            let mut r = EdgeReader::new(black_box(text.as_bytes()), "bench").unwrap();
            let mut sum = 0.0;
            while let Some(row) = r.next_row().unwrap() {
                sum += row.weight;
            }
            sum
        })
    });
    group.bench_function("persistence", |b| {
        b.iter(|| persistence(black_box(&g), &Options::default()).unwrap())
    });
    group.finish();
}

criterion_group!(benches, random_graphs, contact_like, batch, csv_read);
criterion_main!(benches);
