//! Wall time per step and per unit strain of one state point, split by phase (neighbours and
//! pair coefficients, assembly + factorisation, solves, the rest), after a warm-up.
//!
//! `cargo run --release -p suspension --example step_cost -- DIM N PHI STRESS FIDELITY [SOLVER]
//! [WARM_STEPS] [STEPS] [INTEGRATOR] [CG_TOLERANCE]`, e.g. `... -- 2 500 0.78 10 full cholesky 2000
//! 2000 heun`.

use std::time::Instant;
use suspension::space::Space;
use suspension::sparse_hydro::SolverMethod;
use suspension::{Config, Dim2, Dim3, Event, Fidelity, Guards, SimError, Simulation};

fn measure<S: Space>(c: &Config, warm: usize, steps: usize) {
    let t = Instant::now();
    let mut s = Simulation::<S>::new(c).expect("initial configuration");
    let init = t.elapsed().as_secs_f64();
    let run = |s: &mut Simulation<S>, steps: usize, on: &mut dyn FnMut(&Simulation<S>)| {
        let mut guards = Guards {
            max_steps: Some(steps as u64),
            ..Guards::default()
        };
        s.advance_to(
            f64::INFINITY,
            std::iter::empty(),
            &mut guards,
            |s, event| {
                if event == Event::Computed {
                    on(s);
                }
                Ok::<(), SimError>(())
            },
        )
        .expect("step");
    };
    run(&mut s, warm, &mut |_| {});
    let (t0, g0) = (s.times(), s.strain());
    let f0 = s.solver().factor_stats().unwrap_or_default();
    let clock = Instant::now();
    let mut pairs = 0usize;
    let mut gaps = 0usize;
    let mut iterations = 0usize;
    run(&mut s, steps, &mut |s| {
        pairs += s.state().contacts.len();
        iterations += s.state().iterations;
        gaps += s.state().gaps.len();
    });
    let wall = clock.elapsed().as_secs_f64();
    let dg = s.strain() - g0;
    let per = |x: f64| 1e3 * x / steps as f64;
    println!(
        "{}D N={} phi={} stress={} {} {} {}: init {:.1} s; {} steps, strain {:.4}: {:.3} ms/step, \
         {:.0} steps/strain, {:.1} s/strain",
        S::DIM,
        c.particles,
        c.phi,
        c.stress.unwrap_or(f64::NAN),
        c.fidelity.as_str(),
        c.solver.as_str(),
        c.integrator,
        init,
        steps,
        dg,
        1e3 * wall / steps as f64,
        steps as f64 / dg,
        wall / dg
    );
    println!(
        "  per step (ms): pairs {:.3}, prepare {:.3}, solve {:.3}, compute total {:.3}; \
         contacts {:.0}, gaps {:.0}, solver iterations {:.1}",
        per(s.times().pairs - t0.pairs),
        per(s.times().prepare - t0.prepare),
        per(s.times().solve - t0.solve),
        per(s.times().total - t0.total),
        pairs as f64 / steps as f64,
        gaps as f64 / steps as f64,
        iterations as f64 / steps as f64
    );
    if let Some(f) = s.solver().factor_stats() {
        println!(
            "  factorisation: {} symbolic analyses ({:.3} ms/step) in {} factorisations; nnz(R) {}, \
             nnz(L) {}, supernodal {}",
            f.symbolic - f0.symbolic,
            per(f.symbolic_seconds - f0.symbolic_seconds),
            f.numeric - f0.numeric,
            f.nnz_matrix,
            f.nnz_factor,
            f.supernodal
        );
    }
}

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let get = |k: usize, d: &str| a.get(k).cloned().unwrap_or_else(|| d.to_string());
    let dim: usize = get(0, "2").parse().expect("DIM");
    let c = Config {
        dim,
        particles: get(1, "500").parse().expect("N"),
        phi: get(2, "0.78").parse().expect("PHI"),
        stress: Some(get(3, "10").parse().expect("STRESS")),
        fidelity: match get(4, "full").as_str() {
            "drag" => Fidelity::Drag,
            "normal" => Fidelity::Normal,
            _ => Fidelity::Full,
        },
        solver: SolverMethod::parse(&get(5, "cholesky")).expect("SOLVER: cholesky|lagged|pcg"),
        integrator: clap::ValueEnum::from_str(&get(8, "euler"), true)
            .expect("INTEGRATOR: euler|heun|midpoint"),
        cg_tolerance: get(9, &suspension::DEFAULT_CG_TOLERANCE.to_string())
            .parse()
            .expect("CG_TOLERANCE"),
        seed: 3,
        ..Config::default()
    };
    let warm: usize = get(6, "1000").parse().expect("WARM_STEPS");
    let steps: usize = get(7, "1000").parse().expect("STEPS");
    if dim == 2 {
        measure::<Dim2>(&c, warm, steps);
    } else {
        measure::<Dim3>(&c, warm, steps);
    }
}
