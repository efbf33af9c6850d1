//! The time integrators (`integrator = euler | heun | midpoint`): the two-stage ones are second
//! order on a sheared frictional packing and euler first order, they agree where the velocity
//! of every particle is constant, and with implicit springs the two-stage ones relax a
//! pressed pair by the trapezoidal rule.

mod common;

use suspension::{Config, Dim2, Fidelity, Integrator, Simulation};

/// A small frictional packing whose forces are continuous functions of the state: no contact
/// dashpots (`relaxation_time` 0, no tangential dashpot), since a dashpot switching on as a
/// contact forms makes the velocity jump, and no scheme with steps that ignore the jump is
/// better than first order along one trajectory. Contacts 10× softer than the default keep
/// the springs' relaxation resolved at the steps compared (λΔt < 1, the asymptotic regime).
fn packing(integrator: Integrator, disp_max: f64, implicit_springs: bool) -> Config {
    let c = Config::default();
    Config {
        dim: 2,
        particles: 40,
        phi: 0.78,
        stress: Some(10.0),
        seed: 3,
        fidelity: Fidelity::Drag,
        relaxation_time: 0.0,
        tangential_dashpot: false,
        kn_per_stress: 0.1 * c.kn_per_stress,
        integrator,
        disp_max: Some(disp_max),
        implicit_springs,
        ..c
    }
}

/// Shears a branch of `base` with `config` to strain `end` (landing there), by `step`.
fn sheared(base: &Simulation<Dim2>, config: &Config, end: f64) -> Simulation<Dim2> {
    let mut s = base.branch(config).unwrap();
    common::shear_to(&mut s, end);
    assert_eq!(s.strain(), end, "the window ends where it was asked to");
    s
}

/// Largest distance between the particles of two simulations at the same strain, and the
/// difference of the times they took.
fn apart(a: &Simulation<Dim2>, b: &Simulation<Dim2>) -> (f64, f64) {
    let bx = a.sheared_box();
    let d = a
        .positions()
        .iter()
        .zip(b.positions())
        .map(|(p, q)| {
            let (r, _) = bx.minimum_image([p.x, p.y, 0.0], [q.x, q.y, 0.0]);
            (r[0] * r[0] + r[1] * r[1]).sqrt()
        })
        .fold(0.0, f64::max);
    (d, (a.time() - b.time()).abs())
}

#[test]
fn heun_and_midpoint_converge_at_second_order_and_euler_at_first() {
    // From one state, a 0.002-strain window in which no contact forms, breaks, turns
    // frictional or changes between sticking and sliding (11 of 44 contacts slide, 37 are
    // frictional), sheared at steps d, d/2, d/4 and compared with Heun at a far smaller step.
    let mut base = Simulation::<Dim2>::new(&packing(Integrator::Euler, 1e-3, true)).unwrap();
    while base.strain() < 0.1 {
        base.compute().unwrap();
        let dt = base.choose_dt();
        base.advance(dt, None);
    }
    let end = base.strain() + 0.002;
    assert!(
        base.memory().len() > 20,
        "the window starts with frictional contacts"
    );
    let reference = sheared(&base, &packing(Integrator::Heun, 5e-6, false), end);
    let order = |integrator: Integrator, implicit: bool| -> Vec<f64> {
        let errors: Vec<f64> = [1e-3, 5e-4, 2.5e-4]
            .iter()
            .map(|&d| {
                apart(
                    &sheared(&base, &packing(integrator, d, implicit), end),
                    &reference,
                )
                .0
            })
            .collect();
        let p: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        eprintln!("{integrator} (implicit springs {implicit}): errors {errors:?}, orders {p:?}");
        p
    };
    for (integrator, implicit) in [
        (Integrator::Heun, true),
        (Integrator::Midpoint, true),
        (Integrator::Heun, false),
        (Integrator::Midpoint, false),
    ] {
        for p in order(integrator, implicit) {
            assert!(
                p > 1.7,
                "{integrator} (implicit springs {implicit}): order {p:.2}"
            );
        }
    }
    // Euler: first order (with implicit springs still short of its asymptote at these steps,
    // 0.56 and 0.82 when written, the step its springs are implicit over lagging by one).
    for p in order(Integrator::Euler, false) {
        assert!(p > 0.8 && p < 1.2, "euler: order {p:.2}");
    }
    for p in order(Integrator::Euler, true) {
        assert!(p < 1.2, "euler (implicit springs): order {p:.2}");
    }
}

#[test]
fn where_every_particle_moves_at_a_constant_velocity_the_integrators_agree() {
    // Nine spheres far apart on a lattice, drag level: no contact, no pair force, so under
    // stress control every particle follows its streamline of the imposed shear at a constant
    // velocity, and Heun's average and the midpoint's velocity are Euler's, to rounding.
    let c = packing(Integrator::Euler, 1e-3, true);
    let bx = graph_persistence::PeriodicBox::new_2d(30.0, 30.0).unwrap();
    let positions: Vec<_> = (0..9)
        .map(|k| nalgebra::Vector2::new(5.0 + 10.0 * (k % 3) as f64, 4.0 + 10.0 * (k / 3) as f64))
        .collect();
    let base = Simulation::<Dim2>::from_parts(
        &c,
        vec![1.0; 9],
        positions,
        None,
        bx,
        0.0,
        0.0,
        0,
        Vec::new(),
    )
    .unwrap();
    let end = 0.0375;
    let euler = sheared(&base, &c, end);
    assert!(euler.steps() > 30, "{} steps", euler.steps());
    assert!(euler.state().contacts.is_empty());
    for integrator in [Integrator::Heun, Integrator::Midpoint] {
        for implicit_springs in [true, false] {
            let c = Config {
                integrator,
                implicit_springs,
                ..c.clone()
            };
            let other = sheared(&base, &c, end);
            assert_eq!(other.steps(), euler.steps(), "{integrator}");
            let (d, t) = apart(&other, &euler);
            assert!(
                d < 1e-12 && t < 1e-12 * euler.time(),
                "{integrator}: {d:e} {t:e}"
            );
        }
    }
}

#[test]
fn two_stage_steps_relax_a_pressed_pair_by_the_trapezoidal_rule() {
    // Two unit spheres overlapping along x (drag level, μ = 0, a vanishing rate); the overlap
    // obeys dδ/dt = −λ δ with λ = 2 k ā / (ζ + 2γ). With implicit springs both two-stage
    // steps take δ → δ (1 − z/2)/(1 + z/2), z = λ Δt (second order, and stable at any step),
    // whatever step the first stage's springs were implicit over (none in the first step).
    // Checked until the rule itself takes the pair through contact (z > 2).
    for integrator in [Integrator::Heun, Integrator::Midpoint] {
        let c = Config {
            dim: 2,
            particles: 2,
            stress: None,
            rate: Some(1e-9),
            mu: 0.0,
            kn: Some(2000.0),
            fidelity: Fidelity::Drag,
            implicit_springs: true,
            integrator,
            // Steps small enough that z grows through (0, 1] over several steps.
            disp_max: Some(1e-3),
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
        let lambda = 2.0 * s.law().kn
            / (suspension::hydro::drag_translation(1.0) + 2.0 * s.law().normal_dashpot(1.0, 1.0));
        let overlap = |s: &Simulation<Dim2>| 2.0 - (s.positions()[1] - s.positions()[0]).norm();
        let mut largest: f64 = 0.0;
        let mut steps = 0;
        loop {
            s.compute().unwrap();
            let dt = s.choose_dt();
            let before = overlap(&s);
            s.step(dt, None).unwrap();
            let z = lambda * dt;
            let expected = before * (1.0 - 0.5 * z) / (1.0 + 0.5 * z);
            if expected <= 0.0 {
                break;
            }
            let after = overlap(&s);
            assert!(
                (after - expected).abs() <= 1e-9 * before + 1e-14,
                "{integrator} step {steps}: overlap {after:e}, the trapezoidal rule says \
                 {expected:e} (z = {z:.3})"
            );
            largest = largest.max(z);
            steps += 1;
            assert!(steps < 1000, "the pair does not separate");
        }
        eprintln!("{integrator}: {steps} steps checked, up to z = {largest:.3}");
        assert!(largest > 1.0, "{integrator}: steps reached z = {largest}");
    }
}

#[test]
fn a_two_stage_step_that_would_overshoot_is_retried_shorter() {
    // A 2D scene above frictional jamming at high stress (as tests/outcomes.rs): as it jams
    // the contacts stiffen and the velocities grow several-fold within one step. Taken whole
    // with the second stage's velocities, a 3·10⁻³ step then overshot and the run blew up
    // (overlaps of two radii at strain 0.04); rejected and retried shorter, the overlaps stay
    // those of an Euler run at 10⁻³ (below 2 % of a radius).
    for integrator in [Integrator::Heun, Integrator::Midpoint] {
        let c = Config {
            dim: 2,
            particles: 40,
            phi: 0.82,
            stress: Some(50.0),
            seed: 1,
            fidelity: Fidelity::Drag,
            integrator,
            disp_max: Some(3e-3),
            ..Config::default()
        };
        let mut s = Simulation::<Dim2>::new(&c).unwrap();
        let mut largest: f64 = 0.0;
        common::steps(&mut s, 1500, |s| {
            largest = largest.max(s.state().max_overlap())
        });
        assert!(largest < 0.03, "{integrator}: overlap {largest} a");
        assert!(s.rejected_steps() > 0, "{integrator}: no step was rejected");
        eprintln!(
            "{integrator}: {} of {} steps rejected, largest overlap {largest:.4} a",
            s.rejected_steps(),
            s.steps()
        );
    }
}
