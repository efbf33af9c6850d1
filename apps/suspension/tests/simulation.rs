//! Behaviour of the simulator through its public API: balance, stress and rate control,
//! extremes, contact laws inside runs, shifts in frames, resume after a kill, bad checkpoints.
//! These run at the `drag` level (named explicitly; the lubricated levels are covered by
//! `tests/lubricated.rs`).

mod common;

use common::{frames, steps, tmp};
use std::fs;
use std::path::{Path, PathBuf};
use suspension::frames_io;
use suspension::output::{read_rheology, CHECKPOINT_FILE, RHEOLOGY_FILE};
use suspension::space::Gen;
use suspension::{
    Config, Dim2, Dim3, Frame, FrictionBound, InteractionKind, RunOptions, RunStatus, SimError,
    Simulation,
};

/// The test's scene at the `drag` level.
fn cfg(dim: usize, n: usize, phi: f64, stress: f64) -> Config {
    common::scene(dim, n, phi, stress, suspension::Fidelity::Drag)
}

#[test]
fn force_and_torque_balance_hold_after_every_solve_in_2d_and_3d() {
    let mut s2 = Simulation::<Dim2>::new(&cfg(2, 60, 0.8, 10.0)).unwrap();
    let mut contacts = 0;
    steps(&mut s2, 300, |s| {
        contacts += s.state().contacts.len();
        let scale = s
            .state()
            .contacts
            .iter()
            .map(|c| c.fn_spring)
            .fold(1.0, f64::max);
        assert!(
            s.balance_residual() < 1e-7 * scale,
            "{}",
            s.balance_residual()
        );
        // Internal forces: drag-weighted disturbance velocities add to zero.
        let p: nalgebra::Vector2<f64> = s
            .state()
            .velocity
            .iter()
            .zip(s.radii())
            .map(|(g, a)| g.v * *a)
            .sum();
        assert!(p.norm() < 1e-7 * scale, "{p:?}");
    });
    assert!(contacts > 0, "the test must exercise contacts");
    let mut s3 = Simulation::<Dim3>::new(&cfg(3, 60, 0.58, 10.0)).unwrap();
    steps(&mut s3, 100, |s| {
        let scale = s
            .state()
            .contacts
            .iter()
            .map(|c| c.fn_spring)
            .fold(1.0, f64::max);
        assert!(s.balance_residual() < 1e-7 * scale);
    });
}

#[test]
fn solver_residual_is_small_for_both_right_hand_sides() {
    let mut s = Simulation::<Dim2>::new(&cfg(2, 50, 0.8, 50.0)).unwrap();
    steps(&mut s, 200, |_| {});
    s.compute().unwrap();
    // R q1 = rate forces, checked through the public solver interface.
    let n = s.len();
    let mut rhs = vec![Gen::<Dim2>::zero(); n];
    s.solver().add_rate_forces(&mut rhs);
    let mut rq = vec![Gen::<Dim2>::zero(); n];
    s.solver().apply(&s.state().q1, &mut rq);
    let err: f64 = rq
        .iter()
        .zip(&rhs)
        .map(|(a, b)| {
            let d = a.axpy(-1.0, b);
            d.dot(&d)
        })
        .sum::<f64>()
        .sqrt();
    let norm: f64 = rhs.iter().map(|b| b.dot(b)).sum::<f64>().sqrt();
    assert!(err <= 1e-9 * norm.max(1e-300), "{err} vs {norm}");
}

#[test]
fn stress_control_hits_the_target_every_step() {
    for (dim, phi) in [(2, 0.78), (3, 0.55)] {
        let c = cfg(dim, 50, phi, 5.0);
        let check = |sxy: f64| assert!((sxy - 5.0).abs() < 1e-9, "σ_xy = {sxy}");
        if dim == 2 {
            let mut s = Simulation::<Dim2>::new(&c).unwrap();
            steps(&mut s, 300, |s| check(s.state().stress[(0, 1)]));
        } else {
            let mut s = Simulation::<Dim3>::new(&c).unwrap();
            steps(&mut s, 150, |s| check(s.state().stress[(0, 1)]));
        }
    }
}

#[test]
fn the_one_body_stresslet_adds_einsteins_viscosity_and_is_off_by_default() {
    // Each sphere's own stresslet in the imposed strain adds 2.5 φ to η_r in 3D (Einstein),
    // whatever the contacts do; it leaves the motion alone.
    let phi = 0.05;
    let eta = |one_body: bool| {
        let c = Config {
            one_body_stresslet: one_body,
            ..cfg(3, 40, phi, 1.0)
        };
        let mut sim = Simulation::<Dim3>::new(&c).unwrap();
        sim.compute().unwrap();
        (sim.state().stress1[(0, 1)], sim.state().q1.clone())
    };
    let (without, q_without) = eta(false);
    let (with, q_with) = eta(true);
    assert!(
        (with - without - 2.5 * phi).abs() < 1e-12,
        "{with} − {without}"
    );
    assert_eq!(q_with, q_without);
    assert!(!Config::default().one_body_stresslet);
}

#[test]
fn rate_control_keeps_the_rate_and_strain_advances_with_it() {
    let c = Config {
        stress: None,
        rate: Some(0.05),
        ..cfg(2, 50, 0.78, 1.0)
    };
    let mut s = Simulation::<Dim2>::new(&c).unwrap();
    let mut last = 0.0;
    let mut elapsed = 0.0;
    for _ in 0..200 {
        s.compute().unwrap();
        assert_eq!(s.state().rate, 0.05);
        let dt = s.choose_dt();
        s.advance(dt, None);
        elapsed += dt;
        assert!(s.strain() > last);
        last = s.strain();
    }
    assert!((s.strain() - 0.05 * elapsed).abs() < 1e-12);
    // The Lees–Edwards offset follows the strain.
    let bx = s.sheared_box();
    let l = bx.lengths();
    assert!((bx.shear_offset() - (s.strain() * l[1]).rem_euclid(l[0])).abs() < 1e-12);
}

fn run_dir(c: &Config, name: &str) -> (PathBuf, suspension::RunSummary) {
    let d = tmp(name);
    let s = suspension::run(c, &d, false).unwrap();
    (d, s)
}

#[test]
fn extreme_stresses_stay_bounded() {
    for (stress, strain) in [(0.01, 0.05), (1000.0, 0.02)] {
        let c = Config {
            strain,
            frame_every: strain / 5.0,
            ..cfg(2, 60, 0.78, stress)
        };
        let (d, s) = run_dir(&c, &format!("extreme-{stress}"));
        assert!(s.finished);
        let rows = read_rheology(&d.join(RHEOLOGY_FILE)).unwrap();
        assert_eq!(rows.len(), 6);
        for r in &rows {
            assert!(r.shear_rate.is_finite() && r.shear_rate > 0.0, "{r:?}");
            assert!(r.viscosity.is_finite() && r.pressure.is_finite());
            assert!(
                r.max_overlap < 0.05,
                "σ̃ = {stress}: overlap {}",
                r.max_overlap
            );
        }
        fs::remove_dir_all(&d).unwrap();
    }
}

#[test]
fn near_frictionless_jamming_the_run_does_not_blow_up() {
    // φ_A = 0.84, just below frictionless jamming (0.855) and far above frictional jamming:
    // at σ̃ = 2 the flow nearly arrests; a bounded number of steps must stay finite and small.
    let mut s = Simulation::<Dim2>::new(&cfg(2, 80, 0.84, 2.0)).unwrap();
    steps(&mut s, 1500, |s| {
        assert!(s.state().rate.is_finite());
        assert!(s.state().max_overlap() < 0.1, "{}", s.state().max_overlap());
        assert!((s.state().stress[(0, 1)] - 2.0).abs() < 1e-9);
    });
    assert!(s.strain().is_finite() && s.time() > 0.0);
}

#[test]
fn frames_obey_the_contact_laws_and_carry_correct_shifts() {
    for bound in [FrictionBound::FnMinusF0, FrictionBound::Fn] {
        let c = Config {
            strain: 0.1,
            friction_bound: bound,
            ..cfg(2, 60, 0.76, 20.0)
        };
        let (d, _) = run_dir(&c, &format!("laws-{}", bound.as_str()));
        let fr = frames(&d);
        assert_eq!(fr.len(), 11);
        let mut frictional = 0;
        let mut sliding = 0;
        for f in &fr {
            let bx = graph_persistence::PeriodicBox::new_2d(f.box_lengths[0], f.box_lengths[1])
                .unwrap()
                .with_shear_offset(f.shear_offset)
                .unwrap();
            for it in &f.interactions {
                // The stored shift reaches j's image in contact with i.
                let t = bx.translation(it.shift);
                let (pi, pj) = (f.positions[it.i], f.positions[it.j]);
                let r = [pj[0] + t[0] - pi[0], pj[1] + t[1] - pi[1]];
                let dist = (r[0] * r[0] + r[1] * r[1]).sqrt();
                assert!(dist < f.radii[it.i] + f.radii[it.j], "shift {:?}", it.shift);
                let limit = match bound {
                    FrictionBound::FnMinusF0 => it.fn_spring - 1.0,
                    FrictionBound::Fn => it.fn_spring,
                };
                match it.kind {
                    InteractionKind::Frictional => {
                        frictional += 1;
                        assert!(it.fn_spring > 1.0);
                        assert!(it.ft <= limit * (1.0 + 1e-12) + 1e-12);
                        if it.sliding {
                            sliding += 1;
                            assert!((it.ft - limit).abs() <= 1e-9 * limit.max(1.0));
                        }
                    }
                    InteractionKind::Frictionless => {
                        assert!(it.fn_spring <= 1.0 && it.ft == 0.0);
                    }
                    InteractionKind::Lubrication => panic!("no lubrication at drag fidelity"),
                }
            }
        }
        assert!(frictional > 0 && sliding > 0, "{frictional} {sliding}");
        fs::remove_dir_all(&d).unwrap();
    }
}

#[test]
fn friction_appears_at_high_stress_only() {
    let frac = |stress: f64| {
        let c = Config {
            strain: 0.3,
            transient: 0.1,
            ..cfg(2, 100, 0.78, stress)
        };
        let (d, s) = run_dir(&c, &format!("clm-{stress}"));
        fs::remove_dir_all(&d).unwrap();
        s.frictional_fraction
    };
    let low = frac(0.1);
    let high = frac(10.0);
    assert!(low < 0.01, "σ̃ = 0.1: {low}");
    assert!(high > 0.5, "σ̃ = 10: {high}");
}

fn small_run() -> Config {
    Config {
        strain: 0.12,
        frame_every: 0.01,
        frames_per_chunk: 3,
        ..cfg(2, 40, 0.78, 10.0)
    }
}

#[test]
fn resume_after_a_kill_reproduces_the_uninterrupted_run_bit_for_bit() {
    resume_reproduces(
        Config {
            implicit_springs: false,
            ..small_run()
        },
        "explicit",
    );
    // The implicit springs carry a step length from step to step: the checkpoint must too.
    resume_reproduces(
        Config {
            implicit_springs: true,
            ..small_run()
        },
        "implicit",
    );
    // A two-stage step ends on its second stage's solutions, the next step's guesses.
    for integrator in [
        suspension::Integrator::Heun,
        suspension::Integrator::Midpoint,
    ] {
        resume_reproduces(
            Config {
                integrator,
                ..small_run()
            },
            integrator.as_str(),
        );
    }
}

fn resume_reproduces(c: Config, name: &str) {
    let (full, summary) = run_dir(&c, &format!("resume-full-{name}"));
    let steps = summary.steps;
    assert!(steps > 20);
    for (k, stop) in [steps / 3, steps / 2 + 7, steps - 2]
        .into_iter()
        .enumerate()
    {
        let d = tmp(&format!("resume-killed-{name}-{k}"));
        let opts = RunOptions {
            progress: false,
            stop_after_steps: Some(stop),
            ..Default::default()
        };
        let s = suspension::run_with(&c, &d, &opts).unwrap();
        assert!(!s.finished);
        assert!(!suspension::is_finished(&d));
        // Copying the directory mid-run is what a killed process leaves behind.
        let copy = tmp(&format!("resume-copy-{name}-{k}"));
        copy_dir(&d, &copy);
        let resumed = suspension::resume(&copy, false).unwrap();
        assert!(resumed.finished);
        assert_eq!(resumed.steps, steps);
        assert_eq!(
            fs::read(full.join(RHEOLOGY_FILE)).unwrap(),
            fs::read(copy.join(RHEOLOGY_FILE)).unwrap(),
            "stop after {stop}"
        );
        assert_eq!(frames(&full), frames(&copy));
        assert_eq!(suspension::run_status(&copy).unwrap(), RunStatus::Finished);
        fs::remove_dir_all(&d).unwrap();
        fs::remove_dir_all(&copy).unwrap();
    }
    // Resuming a finished run leaves it alone, and reports the wall time it took.
    let again = suspension::resume(&full, false).unwrap();
    assert_eq!(again.frames, summary.frames);
    assert_eq!(again.wall_seconds, summary.wall_seconds);
    assert!(summary.wall_seconds > 0.0);
    fs::remove_dir_all(&full).unwrap();
}

#[test]
fn a_run_killed_before_its_first_checkpoint_starts_again() {
    let c = small_run();
    let (full, _) = run_dir(&c, "early-full");
    let d = tmp("early-killed");
    let opts = RunOptions {
        progress: false,
        stop_after_steps: Some(3),
        ..Default::default()
    };
    suspension::run_with(&c, &d, &opts).unwrap();
    assert!(!d.join(CHECKPOINT_FILE).exists());
    suspension::resume(&d, false).unwrap();
    assert_eq!(
        fs::read(full.join(RHEOLOGY_FILE)).unwrap(),
        fs::read(d.join(RHEOLOGY_FILE)).unwrap()
    );
    fs::remove_dir_all(&d).unwrap();
    fs::remove_dir_all(&full).unwrap();
}

#[test]
fn corrupt_or_missing_checkpoints_are_clear_errors() {
    let c = small_run();
    let d = tmp("corrupt");
    let opts = RunOptions {
        progress: false,
        stop_after_steps: Some(400),
        ..Default::default()
    };
    suspension::run_with(&c, &d, &opts).unwrap();
    let ck = d.join(CHECKPOINT_FILE);
    let mut bytes = fs::read(&ck).unwrap();
    let k = bytes.len() / 2;
    bytes[k] ^= 0x55;
    fs::write(&ck, &bytes).unwrap();
    let e = suspension::resume(&d, false).unwrap_err();
    assert!(matches!(e, SimError::Checkpoint { .. }), "{e}");
    assert!(e.to_string().contains("checksum"), "{e}");
    // Missing while several chunks exist.
    fs::remove_file(&ck).unwrap();
    let chunks = frames_io::list_chunks(&d.join("frames")).unwrap();
    assert!(chunks.len() > 1, "{chunks:?}");
    let e = suspension::resume(&d, false).unwrap_err();
    assert!(e.to_string().contains("missing"), "{e}");
    // Not a run directory at all.
    let e = suspension::resume(&d.join("frames"), false).unwrap_err();
    assert!(e.to_string().contains("run.toml"), "{e}");
    // Starting over an existing run is refused.
    let e = suspension::run(&c, &d, false).unwrap_err();
    assert!(e.to_string().contains("resume"), "{e}");
    fs::remove_dir_all(&d).unwrap();
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            fs::copy(e.path(), target).unwrap();
        }
    }
}

#[test]
fn lfdem_format_writes_text_frames_that_read_back_as_the_columnar_ones() {
    let c = Config {
        format: suspension::FrameFormat::Lfdem,
        ..small_run()
    };
    let (d, _) = run_dir(&c, "lfdem-format");
    let ours = frames(&d);
    let text = suspension::lfdem::read_folder(&d.join(suspension::LFDEM_SUBDIR)).unwrap();
    assert!(!d.join(format!("{}.tmp", suspension::LFDEM_SUBDIR)).exists());
    assert_eq!(text.len(), ours.len());
    for (a, b) in ours.iter().zip(&text) {
        assert_eq!(a.radii, b.radii);
        assert!(
            (a.strain - b.strain).abs() < 1e-6,
            "{} vs {}",
            a.strain,
            b.strain
        );
        let contacts = |f: &Frame| {
            f.interactions
                .iter()
                .filter(|i| i.kind != InteractionKind::Lubrication)
                .count()
        };
        assert_eq!(contacts(a), contacts(b));
        for (p, q) in a.positions.iter().zip(&b.positions) {
            for k in 0..2 {
                let dx = (p[k] - q[k]).abs();
                let dx = dx.min((dx - a.box_lengths[k]).abs()); // a wrap at the wall
                assert!(dx < 1e-4, "position {p:?} vs {q:?}");
            }
        }
    }
    let _ = fs::remove_dir_all(&d);
}

#[test]
fn implicit_springs_relax_a_pressed_pair_by_backward_euler_beyond_the_explicit_bound() {
    // Two unit spheres overlapping by δ along x (drag level, μ = 0, a vanishing imposed rate).
    // With the springs implicit over h each moves at u = ∓ k ā δ / (ζ + 2γ + 2 h k ā) (ζ the
    // drag, γ the contact dashpot), so a step of length dt takes
    // δ → δ (1 − 2 k ā dt / (ζ + 2γ + 2 h k ā)): backward Euler when dt = h, and stable for
    // any dt ≤ h, while explicit Euler (h = 0) diverges beyond dt = 2 (ζ + 2γ) / (2 k ā).
    let c = Config {
        dim: 2,
        particles: 2,
        stress: None,
        rate: Some(1e-9),
        mu: 0.0,
        kn: Some(2000.0),
        fidelity: suspension::Fidelity::Drag,
        implicit_springs: true,
        // Backward Euler: the springs implicit over the whole step.
        integrator: suspension::Integrator::Euler,
        ..Config::default()
    };
    let bx = graph_persistence::PeriodicBox::new_2d(20.0, 20.0).unwrap();
    let at = |x: f64| nalgebra::Vector2::new(x, 10.0);
    let mut s = Simulation::<Dim2>::from_parts(
        &c,
        vec![1.0, 1.0],
        vec![at(5.0), at(6.99)],
        None,
        bx,
        0.0,
        0.0,
        0,
        Vec::new(),
    )
    .unwrap();
    let k = s.law().kn;
    let gamma = s.law().normal_dashpot(1.0, 1.0);
    let zeta = suspension::hydro::drag_translation(1.0);
    let explicit_limit = (zeta + 2.0 * gamma) / k;
    let overlap = |s: &Simulation<Dim2>| 2.0 - (s.positions()[1] - s.positions()[0]).norm();
    let mut longest: f64 = 0.0;
    let mut step = 0;
    while overlap(&s) > 1e-9 {
        s.compute().unwrap();
        let h = s.state().spring_dt;
        assert_eq!(
            h == 0.0,
            step == 0,
            "only the first step is explicit (h = {h})"
        );
        let dt = s.choose_dt();
        assert!(step == 0 || dt <= h);
        let before = overlap(&s);
        s.advance(dt, None);
        let expected = before * (1.0 - 2.0 * k * dt / (zeta + 2.0 * gamma + 2.0 * h * k));
        let after = overlap(&s);
        assert!(
            (after - expected).abs() <= 1e-9 * before + 1e-14,
            "step {step}: overlap {after:e}, backward Euler says {expected:e}"
        );
        assert!(
            after > 0.0 && after < before,
            "step {step}: {before:e} → {after:e}"
        );
        longest = longest.max(dt);
        step += 1;
        assert!(step < 1000, "the pair does not separate");
    }
    assert!(
        longest > 10.0 * explicit_limit,
        "steps reached {longest:e}, explicit Euler is unstable beyond {explicit_limit:e}"
    );
}

#[test]
fn a_branch_with_the_same_config_follows_its_origin_and_a_softer_one_departs() {
    // Euler's short steps: the branch's explicit first spring step departs from the origin's
    // implicit one by an amount that grows with the step.
    let c = Config {
        integrator: suspension::Integrator::Euler,
        disp_max: Some(1e-3),
        ..cfg(2, 40, 0.75, 5.0)
    };
    let mut a = Simulation::<Dim2>::new(&c).unwrap();
    steps(&mut a, 30, |_| {});
    let mut same = a.branch(&c).unwrap();
    let mut softer = a
        .branch(&Config {
            kn_per_stress: 0.5 * c.kn_per_stress,
            ..c.clone()
        })
        .unwrap();
    assert_eq!(same.positions(), a.positions());
    assert_eq!(
        same.memory().len(),
        a.memory().len(),
        "the contact memory comes along"
    );
    steps(&mut a, 30, |_| {});
    steps(&mut same, 30, |_| {});
    steps(&mut softer, 30, |_| {});
    // The branch's solver starts afresh, so it follows to rounding, not bit for bit.
    let apart = |b: &Simulation<Dim2>| {
        b.positions()
            .iter()
            .zip(a.positions())
            .map(|(p, q)| (*p - *q).norm())
            .fold(0.0, f64::max)
    };
    assert!(apart(&same) < 1e-4, "{}", apart(&same));
    assert_eq!(same.steps(), a.steps());
    assert!(
        apart(&softer) > 10.0 * apart(&same),
        "{} vs {}",
        apart(&softer),
        apart(&same)
    );
}
