//! Steps per second at the drag level (2D N = 2000, 3D N = 500), one `full`-level step
//! (pairs + assembly + factorisation + both solves + stress; 2D N = 500, 2000, 8000 and 3D
//! N = 500, 2000, with the `cholesky` and `lagged` solvers), and the neighbour search alone.
//! Run: `cargo bench -p suspension --bench simulation` (the N = 8000 set-up takes minutes).

use criterion::{criterion_group, criterion_main, Criterion};
use suspension::geometry::cell_list_pairs;
use suspension::space::Space;
use suspension::sparse_hydro::SolverMethod;
use suspension::{Config, Dim2, Dim3, Fidelity, Simulation};

fn config(dim: usize, n: usize, phi: f64) -> Config {
    Config {
        dim,
        particles: n,
        phi,
        stress: Some(10.0),
        seed: 5,
        fidelity: Fidelity::Drag,
        ..Config::default()
    }
}

fn full(dim: usize, n: usize, phi: f64) -> Config {
    Config {
        fidelity: Fidelity::Full,
        ..config(dim, n, phi)
    }
}

/// A simulation sheared for `warm` steps so that the contact network has formed.
fn warmed<S: Space>(c: &Config, warm: usize) -> Simulation<S> {
    let mut s = Simulation::<S>::new(c).expect("initial configuration");
    for _ in 0..warm {
        step(&mut s);
    }
    s
}

fn bench_steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("drag step");
    g.sample_size(20);
    let mut s2 = warmed::<Dim2>(&config(2, 2000, 0.78), 1500);
    g.bench_function("2D N=2000 phi=0.78 stress=10", |b| b.iter(|| step(&mut s2)));
    let mut s3 = warmed::<Dim3>(&config(3, 500, 0.56), 1500);
    g.bench_function("3D N=500 phi=0.56 stress=10", |b| b.iter(|| step(&mut s3)));
    g.finish();
}

fn bench_full_steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("full step");
    g.sample_size(10);
    let sizes = [
        (2, 500, 0.78),
        (2, 2000, 0.78),
        (2, 8000, 0.78),
        (3, 500, 0.56),
        (3, 2000, 0.56),
    ];
    for (dim, n, phi) in sizes {
        // `sparsified`, the 3D default, loses to Cholesky in 2D (docs/performance.md, the `--solver sparsified` bullet).
        let solvers: &[SolverMethod] = if dim == 3 {
            &[
                SolverMethod::Cholesky,
                SolverMethod::Lagged,
                SolverMethod::Sparsified,
            ]
        } else {
            &[SolverMethod::Cholesky, SolverMethod::Lagged]
        };
        for &solver in solvers {
            let c = Config {
                solver,
                ..full(dim, n, phi)
            };
            let name = format!("{dim}D N={n} phi={phi} stress=10 {}", solver.as_str());
            // Enough steps for the network to form, fewer for the big systems.
            let warm = if n > 2000 { 150 } else { 300 };
            if dim == 2 {
                let mut s = warmed::<Dim2>(&c, warm);
                g.bench_function(name, |b| b.iter(|| step(&mut s)));
            } else {
                let mut s = warmed::<Dim3>(&c, warm);
                g.bench_function(name, |b| b.iter(|| step(&mut s)));
            }
        }
    }
    g.finish();
}

/// One step by the configured integrator.
fn step<S: Space>(s: &mut Simulation<S>) {
    s.compute().unwrap();
    let dt = s.choose_dt();
    s.step(dt, None).unwrap();
}

fn bench_neighbours(c: &mut Criterion) {
    let mut g = c.benchmark_group("neighbour search");
    let s2 = warmed::<Dim2>(&config(2, 2000, 0.78), 0);
    let p2: Vec<[f64; 3]> = s2.positions().iter().map(|&p| Dim2::to3(p)).collect();
    let b2 = s2.unsheared_box().with_strain(0.37).unwrap();
    g.bench_function("2D N=2000 cell list r=3.8", |b| {
        b.iter(|| cell_list_pairs(&b2, &p2, 3.8))
    });
    let s3 = warmed::<Dim3>(&config(3, 500, 0.56), 0);
    let p3: Vec<[f64; 3]> = s3.positions().iter().map(|&p| Dim3::to3(p)).collect();
    let b3 = s3.unsheared_box().with_strain(0.37).unwrap();
    g.bench_function("3D N=500 cell list r=3.8", |b| {
        b.iter(|| cell_list_pairs(&b3, &p3, 3.8))
    });
    g.finish();
}

criterion_group!(benches, bench_steps, bench_full_steps, bench_neighbours);
criterion_main!(benches);
