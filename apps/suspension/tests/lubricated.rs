//! The `normal` and `full` fidelity levels inside the simulator: the solve balances forces,
//! the assembled matrix is symmetric positive definite and dissipative, a pair pushed together
//! slows as the 1/h squeeze predicts, stress control hits its target, rotations are left out
//! when nothing needs them, frames list the lubricating gaps, and resume is bit-identical.

mod common;

use common::{frames, scene as cfg, steps, tmp};
use std::fs;
use suspension::hydro::{HydroProblem, ResistanceSolver, TensorPair};
use suspension::lubrication::{g, pair_resistance_delta, pair_stresslet, LubricationLevel};
use suspension::output::RHEOLOGY_FILE;
use suspension::space::{Gen, Space};
use suspension::sparse_hydro::{SolverMethod, SparseSolver};
use suspension::{
    Config, Dim2, Dim3, Event, Fidelity, Guards, Integrator, InteractionKind, RunOptions,
    Simulation,
};

const LEVELS: [Fidelity; 2] = [Fidelity::Normal, Fidelity::Full];

#[test]
fn the_solve_balances_forces_to_1e_10_relative() {
    for fidelity in LEVELS {
        for solver in [
            SolverMethod::Cholesky,
            SolverMethod::Lagged,
            SolverMethod::Pcg,
            SolverMethod::Sparsified,
        ] {
            let c = Config {
                solver,
                cg_tolerance: 1e-12,
                predictor_cg_tolerance: 1e-12,
                ..cfg(2, 60, 0.78, 10.0, fidelity)
            };
            let mut s = Simulation::<Dim2>::new(&c).unwrap();
            let (mut gaps, mut contacts, mut worst) = (0, 0, 0.0f64);
            steps(&mut s, 150, |s| {
                gaps += s.state().gaps.len();
                contacts += s.state().contacts.len();
                worst = worst.max(s.balance_residual_relative());
            });
            assert!(gaps > 0 && contacts > 0, "{gaps} gaps, {contacts} contacts");
            assert!(worst < 1e-10, "{fidelity:?} {solver:?}: {worst:e}");
        }
        let c = Config {
            cg_tolerance: 1e-12,
            predictor_cg_tolerance: 1e-12,
            ..cfg(3, 60, 0.56, 10.0, fidelity)
        };
        let mut s = Simulation::<Dim3>::new(&c).unwrap();
        let mut worst = 0.0f64;
        steps(&mut s, 60, |s| {
            worst = worst.max(s.balance_residual_relative())
        });
        assert!(worst < 1e-10, "3D {fidelity:?}: {worst:e}");
    }
}

#[test]
fn the_sparsified_solve_follows_the_direct_one() {
    // Same scene, same steps: at a CG tolerance of 10⁻¹² the two solvers differ by it only,
    // so over a short run (before the dynamics' chaos amplifies it) the states agree closely.
    let run = |solver| {
        let c = Config {
            solver,
            cg_tolerance: 1e-12,
            predictor_cg_tolerance: 1e-12,
            ..cfg(3, 60, 0.56, 10.0, Fidelity::Full)
        };
        let mut s = Simulation::<Dim3>::new(&c).unwrap();
        let mut iterations = 0;
        steps(&mut s, 40, |s| iterations += s.state().iterations);
        (s.positions().to_vec(), s.strain(), iterations)
    };
    let (direct, strain_direct, _) = run(SolverMethod::Cholesky);
    let (cg, strain_cg, iterations) = run(SolverMethod::Sparsified);
    assert!(
        iterations > 40,
        "the sparsified solve iterates: {iterations}"
    );
    assert!((strain_direct - strain_cg).abs() < 1e-9 * strain_direct);
    let worst = direct
        .iter()
        .zip(&cg)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-8, "largest position difference {worst:e}");
}

#[test]
fn the_cg_tolerance_sets_where_the_iterative_solves_stop() {
    // 3D's sparsified solve: a looser stopping rule takes fewer iterations and leaves a
    // force-balance residual of its own size, the tight one a residual of round-off.
    let run = |cg_tolerance| {
        let c = Config {
            cg_tolerance,
            predictor_cg_tolerance: cg_tolerance,
            ..cfg(3, 60, 0.56, 10.0, Fidelity::Full)
        };
        let mut s = Simulation::<Dim3>::new(&c).unwrap();
        let (mut iterations, mut worst) = (0, 0.0f64);
        steps(&mut s, 40, |s| {
            iterations += s.state().iterations;
            worst = worst.max(s.balance_residual_relative());
        });
        (iterations, worst)
    };
    let (tight, tight_residual) = run(1e-12);
    let (loose, loose_residual) = run(1e-5);
    assert!(
        (loose as f64) < 0.8 * tight as f64,
        "iterations: {loose} at 1e-5 against {tight} at 1e-12"
    );
    assert!(tight_residual < 1e-10, "{tight_residual:e}");
    assert!(
        loose_residual > 1e3 * tight_residual && loose_residual < 1e-3,
        "{loose_residual:e} against {tight_residual:e}"
    );
}

#[test]
fn a_midpoint_steps_first_stage_stops_at_the_predictor_tolerance_except_at_frames() {
    // Balance residual of every first-stage state, split by whether it was a frame; and the
    // iterations of the whole run.
    let run = |integrator, predictor_cg_tolerance| {
        let c = Config {
            integrator,
            cg_tolerance: 1e-12,
            predictor_cg_tolerance,
            ..cfg(3, 60, 0.56, 10.0, Fidelity::Full)
        };
        let mut s = Simulation::<Dim3>::new(&c).unwrap();
        let frames = (1..=8).map(|k| 0.004 * k as f64);
        let (mut framed, mut other) = (Vec::new(), Vec::new());
        let (mut last, mut iterations) = (f64::NAN, 0);
        let mut is_frame = false;
        s.advance_to(0.032, frames, &mut Guards::default(), |s, event| {
            match event {
                Event::Computed => {
                    last = s.balance_residual_relative();
                    is_frame = false;
                    iterations += s.state().iterations;
                }
                Event::Frame => is_frame = true,
                Event::Stepped { .. } => {
                    iterations += s.state().iterations;
                    if is_frame { &mut framed } else { &mut other }.push(last)
                }
            }
            Ok::<(), suspension::SimError>(())
        })
        .unwrap();
        let worst = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
        assert!(
            framed.len() >= 4 && other.len() >= 4,
            "{framed:?} {other:?}"
        );
        (worst(&framed), worst(&other), iterations)
    };
    let (frames, others, loose) = run(Integrator::Midpoint, 1e-2);
    assert!(
        frames < 1e-10,
        "frames are solved to cg_tolerance: {frames:e}"
    );
    assert!(
        others > 1e-6 && others < 1e-1,
        "the other first stages stop early: {others:e}"
    );
    let (_, tight_others, tight) = run(Integrator::Midpoint, 1e-12);
    assert!(tight_others < 1e-10, "{tight_others:e}");
    assert!(
        (loose as f64) < 0.8 * tight as f64,
        "iterations: {loose} with a loose first stage against {tight}"
    );
    // Heun's step takes the first stage's velocities too: it ignores the key.
    let (_, heun_others, _) = run(Integrator::Heun, 1e-2);
    assert!(heun_others < 1e-10, "{heun_others:e}");
}

#[test]
fn an_unconverged_sparsified_solve_falls_back_to_the_direct_answer() {
    let mut s = Simulation::<Dim3>::new(&cfg(3, 60, 0.56, 10.0, Fidelity::Full)).unwrap();
    steps(&mut s, 30, |_| {});
    s.compute().unwrap();
    let problem = HydroProblem {
        radii: s.radii(),
        pairs: &[],
        tensor_pairs: &s.state().tensor,
    };
    let rhs: Vec<Gen<Dim3>> = s
        .state()
        .velocity
        .iter()
        .map(|g| Gen {
            v: g.v * 2.0 + Dim3::ex(),
            w: g.w,
        })
        .collect();
    let solve = |method, max_iterations| {
        let mut solver = SparseSolver::<Dim3>::new(method, true);
        solver.pcg.max_iterations = max_iterations;
        solver.prepare(&problem).unwrap();
        let mut q = vec![Gen::<Dim3>::zero(); rhs.len()];
        let stats = solver.solve(&rhs, &mut q).unwrap();
        (q, stats.iterations)
    };
    let (direct, _) = solve(SolverMethod::Cholesky, 1);
    let (converged, iterations) = solve(SolverMethod::Sparsified, 20_000);
    let (fallen_back, _) = solve(SolverMethod::Sparsified, 1);
    assert!(
        iterations > 1,
        "the sparsified solve iterates: {iterations}"
    );
    let scale = direct.iter().map(|g| g.v.norm()).fold(0.0, f64::max);
    for (q, what) in [(&converged, "converged"), (&fallen_back, "fallen back")] {
        let worst = direct
            .iter()
            .zip(q)
            .map(|(a, b)| (a.v - b.v).norm() + (a.w - b.w).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9 * scale, "{what}: {worst:e}");
    }
    // The fallback is the direct solve itself, bit for bit.
    assert!(direct
        .iter()
        .zip(&fallen_back)
        .all(|(a, b)| a.v == b.v && a.w == b.w));
}

/// The sparse solver prepared with a simulation's current pairs.
fn solver_of<S: Space>(s: &Simulation<S>, rotations: bool) -> SparseSolver<S> {
    let mut solver = SparseSolver::<S>::new(SolverMethod::Cholesky, rotations);
    solver
        .prepare(&HydroProblem {
            radii: s.radii(),
            pairs: &[],
            tensor_pairs: &s.state().tensor,
        })
        .unwrap();
    solver
}

#[test]
fn the_assembled_matrix_is_symmetric_positive_definite_and_dissipative() {
    for fidelity in LEVELS {
        let mut s = Simulation::<Dim2>::new(&cfg(2, 40, 0.78, 10.0, fidelity)).unwrap();
        steps(&mut s, 200, |_| {});
        s.compute().unwrap();
        assert!(!s.state().gaps.is_empty());
        let solver = solver_of(&s, true);
        let m = solver.matrix().unwrap().to_dense();
        let asym = (&m - m.transpose()).amax();
        assert!(asym <= 1e-14 * m.amax(), "asymmetry {asym}");
        let eig = m.clone().symmetric_eigenvalues();
        let min = eig.iter().cloned().fold(f64::INFINITY, f64::min);
        // The one-body drag bounds the spectrum from below (every pair block is PSD).
        assert!(min >= 1.0 - 1e-9, "{fidelity:?}: smallest eigenvalue {min}");
        // Dissipation of the actual motion, Uᵀ R U ≥ 0, through the trait's apply.
        let mut rq = vec![Gen::<Dim2>::zero(); s.len()];
        solver.apply(&s.state().velocity, &mut rq);
        let diss: f64 = s
            .state()
            .velocity
            .iter()
            .zip(&rq)
            .map(|(u, f)| u.dot(f))
            .sum();
        assert!(diss > 0.0, "{diss}");
    }
    // 3D full: 6 dofs per particle.
    let mut s = Simulation::<Dim3>::new(&cfg(3, 40, 0.56, 10.0, Fidelity::Full)).unwrap();
    steps(&mut s, 50, |_| {});
    s.compute().unwrap();
    let solver = solver_of(&s, true);
    let m = solver.matrix().unwrap().to_dense();
    assert_eq!(m.nrows(), 6 * s.len());
    assert!((&m - m.transpose()).amax() <= 1e-14 * m.amax());
    let min = m
        .symmetric_eigenvalues()
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    assert!(min > 0.0, "{min}");
}

/// `dh/dt` of a lone pair pushed together by ±F along n, through the simulator's solver.
fn approach_rate<S: Space>(solver: &mut SparseSolver<S>, ai: f64, aj: f64, h: f64) -> f64 {
    let n3 = nalgebra::Vector3::new(0.6, 0.8, 0.0);
    let xi = 2.0 * h / (ai + aj);
    let res = pair_resistance_delta(ai, aj, n3, xi, 1e-3, LubricationLevel::Full);
    let st = pair_stresslet(ai, aj, n3, xi, 1e-3, LubricationLevel::Full);
    let pair = TensorPair {
        i: 0,
        j: 1,
        resistance: res,
        rate_forces: [nalgebra::Vector3::zeros(); 4],
        stresslet: Some(st),
    };
    solver
        .prepare(&HydroProblem {
            radii: &[ai, aj],
            pairs: &[],
            tensor_pairs: &[pair],
        })
        .unwrap();
    let n = S::from3([0.6, 0.8, 0.0]);
    let force = 2.0;
    let rhs = vec![
        Gen::<S> {
            v: n * force,
            w: S::ang_zero(),
        },
        Gen::<S> {
            v: n * (-force),
            w: S::ang_zero(),
        },
    ];
    let mut q = vec![Gen::<S>::zero(); 2];
    solver.solve(&rhs, &mut q).unwrap();
    S::dot(q[1].v - q[0].v, n)
}

fn approach<S: Space>() {
    // Drag + squeeze: dh/dt = −(a_i+a_j) F s / (a_i a_j s + K (a_i+a_j)), s = ξ+δ,
    // K = a_i g1(λ); integrated: a_i a_j (s − s0) + K (a_i+a_j) ln(s/s0) = −2 F t. Once the
    // drag term fades, the gap closes exponentially: the 1/h squeeze singularity.
    for &(ai, aj) in &[(1.0, 1.0), (1.0, 1.4)] {
        let mut solver = SparseSolver::<S>::new(SolverMethod::Cholesky, true);
        let (force, sum, delta) = (2.0, ai + aj, 1e-3);
        let k = ai * g::xa(aj / ai);
        let s_of = |h: f64| 2.0 * h / sum + delta;
        let h0 = 0.3;
        let s0 = s_of(h0);
        let t_of = |s: f64| -(ai * aj * (s - s0) + k * sum * (s / s0).ln()) / (2.0 * force);
        let t_end = t_of(4.0 * delta);
        let n_steps = 1000;
        let dt = t_end / n_steps as f64;
        let (mut h, mut t) = (h0, 0.0);
        for step in 0..n_steps {
            let mut f = |h: f64| approach_rate(&mut solver, ai, aj, h);
            let k1 = f(h);
            let k2 = f(h + 0.5 * dt * k1);
            let k3 = f(h + 0.5 * dt * k2);
            let k4 = f(h + dt * k3);
            h += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            t += dt;
            if step % 100 == 99 {
                let exact = t_of(s_of(h));
                assert!(
                    (t - exact).abs() < 1e-6 * t,
                    "{}D ai {ai} aj {aj}: t {t} vs {exact} at h {h}",
                    S::DIM
                );
            }
        }
        assert!(h > 0.0 && h < 0.02 * h0, "gap {h}");
        // Late: the approach speed is proportional to the gap (d ln h/dt → const).
        let r1 = approach_rate(&mut solver, ai, aj, h) / (s_of(h));
        let r2 = approach_rate(&mut solver, ai, aj, 2.0 * h) / (s_of(2.0 * h));
        assert!((r1 / r2 - 1.0).abs() < 0.05, "{r1} vs {r2}");
    }
}

#[test]
fn a_pair_approaching_under_constant_force_slows_as_one_over_h_predicts() {
    approach::<Dim2>();
    approach::<Dim3>();
}

#[test]
fn stress_control_hits_the_target_at_normal_and_full() {
    for fidelity in LEVELS {
        for (stress, n_steps) in [(1.0, 150), (10.0, 150)] {
            let c = cfg(2, 50, 0.78, stress, fidelity);
            let mut s = Simulation::<Dim2>::new(&c).unwrap();
            steps(&mut s, n_steps, |s| {
                let sxy = s.state().stress[(0, 1)];
                assert!(
                    (sxy - stress).abs() < 1e-9 * stress,
                    "{fidelity:?} σ̃ {stress}: σ_xy = {sxy}"
                );
                assert!(s.state().rate > 0.0);
            });
        }
        let mut s = Simulation::<Dim3>::new(&cfg(3, 50, 0.55, 5.0, fidelity)).unwrap();
        steps(&mut s, 60, |s| {
            assert!((s.state().stress[(0, 1)] - 5.0).abs() < 1e-9 * 5.0);
        });
    }
}

#[test]
fn lubrication_raises_the_viscosity_and_its_stresslets_carry_stress() {
    // Same configuration, same step count: the lubricated levels resist the flow more.
    let mut rates = Vec::new();
    for fidelity in [Fidelity::Drag, Fidelity::Normal, Fidelity::Full] {
        let mut s = Simulation::<Dim2>::new(&cfg(2, 60, 0.76, 1.0, fidelity)).unwrap();
        let mut sum = 0.0;
        steps(&mut s, 100, |s| sum += s.state().rate);
        rates.push(sum / 100.0);
        if fidelity != Fidelity::Drag {
            // With the contacts' share removed, the gaps' stresslets still carry shear stress.
            let lub = s
                .solver()
                .stresslet_sum(&s.state().velocity, s.state().rate);
            let one_body: f64 = s.radii().iter().map(|a| a.powi(3)).sum::<f64>() * 10.0 / 9.0
                * 0.5
                * s.state().rate;
            assert!(lub[(0, 1)] > one_body, "{} vs {one_body}", lub[(0, 1)]);
        }
    }
    assert!(rates[1] < rates[0] && rates[2] < rates[1], "{rates:?}");
}

#[test]
fn rotations_are_left_out_without_friction_or_shear_modes() {
    let c = Config {
        mu: 0.0,
        ..cfg(2, 50, 0.78, 10.0, Fidelity::Normal)
    };
    let mut s = Simulation::<Dim2>::new(&c).unwrap();
    assert!(!s.lubrication().unwrap().rotations);
    steps(&mut s, 100, |s| {
        assert!(s.state().velocity.iter().all(|g| g.w == 0.0));
        assert!(s.balance_residual_relative() < 1e-10);
    });
    // 3D: translations only (3 dofs per particle instead of 6).
    let c3 = Config {
        mu: 0.0,
        cg_tolerance: 1e-12,
        predictor_cg_tolerance: 1e-12,
        ..cfg(3, 50, 0.56, 10.0, Fidelity::Normal)
    };
    let mut s3 = Simulation::<Dim3>::new(&c3).unwrap();
    steps(&mut s3, 40, |s| {
        assert!(s
            .state()
            .velocity
            .iter()
            .all(|g| g.w == nalgebra::Vector3::zeros()));
        assert!(s.balance_residual_relative() < 1e-10);
        assert!((s.state().stress[(0, 1)] - 10.0).abs() < 1e-9 * 10.0);
    });
    // Kept in on request, they change nothing but the cost: the same rheology to round-off.
    let all = Config {
        solve_all_dofs: true,
        ..c.clone()
    };
    let mut reduced = Simulation::<Dim2>::new(&c).unwrap();
    let mut kept = Simulation::<Dim2>::new(&all).unwrap();
    assert!(kept.lubrication().unwrap().rotations);
    let mut worst = 0.0f64;
    for _ in 0..100 {
        reduced.compute().unwrap();
        kept.compute().unwrap();
        assert!(kept.state().velocity.iter().all(|g| g.w.abs() < 1e-12));
        assert_eq!(reduced.state().contacts.len(), kept.state().contacts.len());
        worst = worst
            .max((reduced.state().rate - kept.state().rate).abs() / reduced.state().rate.abs());
        // Advance both with the reduced run's step so that they stay comparable.
        let dt = reduced.choose_dt();
        reduced.advance(dt, None);
        kept.advance(dt, None);
    }
    assert!(worst < 1e-9, "shear rates differ by {worst:e}");
    for (mu, fidelity) in [(1.0, Fidelity::Normal), (0.0, Fidelity::Full)] {
        let c = Config {
            mu,
            ..cfg(2, 50, 0.78, 10.0, fidelity)
        };
        let s = Simulation::<Dim2>::new(&c).unwrap();
        assert!(s.lubrication().unwrap().rotations, "μ {mu} {fidelity:?}");
    }
}

#[test]
fn rate_control_works_at_full() {
    let c = Config {
        stress: None,
        rate: Some(0.05),
        ..cfg(2, 50, 0.78, 1.0, Fidelity::Full)
    };
    let mut s = Simulation::<Dim2>::new(&c).unwrap();
    let mut elapsed = 0.0;
    for _ in 0..100 {
        s.compute().unwrap();
        assert_eq!(s.state().rate, 0.05);
        assert!(s.state().stress[(0, 1)].is_finite() && s.state().stress[(0, 1)] > 0.0);
        assert!(s.balance_residual_relative() < 1e-10);
        let dt = s.choose_dt();
        s.advance(dt, None);
        elapsed += dt;
    }
    assert!((s.strain() - 0.05 * elapsed).abs() < 1e-12);
}

#[test]
fn frames_list_the_lubricating_gaps_within_xi_max() {
    let c = Config {
        strain: 0.03,
        frame_every: 0.01,
        ..cfg(2, 50, 0.78, 10.0, Fidelity::Full)
    };
    let d = tmp("frames");
    suspension::run(&c, &d, false).unwrap();
    let fr = frames(&d);
    let mut lub = 0;
    for f in &fr {
        let bx = graph_persistence::PeriodicBox::new_2d(f.box_lengths[0], f.box_lengths[1])
            .unwrap()
            .with_shear_offset(f.shear_offset)
            .unwrap();
        for w in f.interactions.windows(2) {
            assert!((w[0].i, w[0].j) < (w[1].i, w[1].j), "rows sorted by pair");
        }
        for it in &f.interactions {
            let t = bx.translation(it.shift);
            let (pi, pj) = (f.positions[it.i], f.positions[it.j]);
            let r = [pj[0] + t[0] - pi[0], pj[1] + t[1] - pi[1]];
            let dist = (r[0] * r[0] + r[1] * r[1]).sqrt();
            let sum = f.radii[it.i] + f.radii[it.j];
            let xi = 2.0 * (dist - sum) / sum;
            match it.kind {
                InteractionKind::Lubrication => {
                    lub += 1;
                    assert!((-1e-9..0.5 + 1e-9).contains(&xi), "ξ = {xi}");
                    assert_eq!((it.fn_total, it.fn_spring, it.ft), (0.0, 0.0, 0.0));
                }
                _ => assert!(xi < 0.0),
            }
        }
    }
    assert!(lub > 0);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn resume_after_a_kill_is_bit_identical_at_full() {
    // The lagged solver carries a factor from step to step that no checkpoint stores: it
    // must drop it at every checkpoint for the resumed run to match; a Heun step solves twice
    // with it.
    for (solver, integrator) in [
        (SolverMethod::Cholesky, Integrator::Euler),
        (SolverMethod::Lagged, Integrator::Euler),
        (SolverMethod::Lagged, Integrator::Heun),
    ] {
        let c = Config {
            strain: 0.04,
            frame_every: 0.005,
            frames_per_chunk: 2,
            solver,
            integrator,
            ..cfg(2, 40, 0.78, 10.0, Fidelity::Full)
        };
        let name = format!("{}-{integrator}", solver.as_str());
        let full = tmp(&format!("resume-full-{name}"));
        let summary = suspension::run(&c, &full, false).unwrap();
        let d = tmp(&format!("resume-killed-{name}"));
        let opts = RunOptions {
            progress: false,
            stop_after_steps: Some(summary.steps / 2 + 3),
            ..Default::default()
        };
        let s = suspension::run_with(&c, &d, &opts).unwrap();
        assert!(!s.finished);
        let resumed = suspension::resume(&d, false).unwrap();
        assert!(resumed.finished);
        assert_eq!(resumed.steps, summary.steps);
        assert_eq!(
            fs::read(full.join(RHEOLOGY_FILE)).unwrap(),
            fs::read(d.join(RHEOLOGY_FILE)).unwrap(),
            "{name}"
        );
        assert_eq!(frames(&full), frames(&d));
        fs::remove_dir_all(&d).unwrap();
        fs::remove_dir_all(&full).unwrap();
    }
}

#[test]
fn auto_solver_is_cholesky_in_2d_sparsified_in_3d_and_pcg_for_large_3d_systems() {
    use suspension::sparse_hydro::AUTO_PCG_ABOVE_3D;
    let auto = SolverMethod::Auto;
    assert_eq!(auto.resolve(2, 100_000), SolverMethod::Cholesky);
    assert_eq!(auto.resolve(3, AUTO_PCG_ABOVE_3D), SolverMethod::Sparsified);
    assert_eq!(auto.resolve(3, AUTO_PCG_ABOVE_3D + 1), SolverMethod::Pcg);
    assert_eq!(
        SolverMethod::Lagged.resolve(3, 10_000),
        SolverMethod::Lagged
    );
    assert_eq!(Config::default().solver, auto);
    let s = Simulation::<Dim3>::new(&cfg(3, 60, 0.56, 1.0, Fidelity::Full)).unwrap();
    assert_eq!(s.solver().name(), "sparse-sparsified-cg");
    let s = Simulation::<Dim2>::new(&cfg(2, 60, 0.78, 1.0, Fidelity::Full)).unwrap();
    assert_eq!(s.solver().name(), "sparse-cholesky");
}
