//! Paired comparison from the same states: are the implicit-spring default and the default
//! contact stiffness biased in the thickened (chaotic) regime, where single long runs of two
//! settings differ by their run-to-run spread?
//!
//! One default run is sheared past a transient; from each of `WINDOWS` states along it (every
//! `SPACING` strain) every row of the chosen set is sheared `SETTLE` strain, then measured over
//! `WINDOW` strain. Over windows shorter than the trajectories take to part, the rows see the
//! same particles, so the window-by-window differences of η_r = σ̃ Δt / Δγ measure the
//! settings, not the chaos. The first row is the reference.
//! - `schemes`: time integration; the reference is the explicit scheme at half its stability
//!   step. They start from identical states, so `SETTLE` 0 will do.
//! - `tolerance`: the accuracy knob (`tolerance` 10⁻³ … 2·10⁻²) and the reference
//!   simulator's scheme (explicit springs, step from `disp_max` = 10⁻³ alone), against the
//!   same reference as `schemes`: what each tolerance delivers, and the bar it must meet.
//! - `integrators`: the second-order two-stage integrators (`heun`, `midpoint`; implicit
//!   springs) at growing `disp_max`, with the euler default and the reference simulator's
//!   scheme, against the same reference as `schemes`.
//! - `halving`: the midpoint default against midpoint at a quarter of its step, where the
//!   explicit reference is too expensive (σ̃ ≥ 50 in 3D).
//! - `cg`: where the conjugate-gradient solves stop (`cg_tolerance` 10⁻¹⁰ … 10⁻³) against the
//!   10⁻¹² of earlier runs.
//! - `predictor`: where the first stage of a midpoint step stops (`predictor_cg_tolerance`
//!   10⁻⁴ … 10⁻¹, the rest at 10⁻⁶), with the 10⁻⁶ of both stages, against `cg`'s reference,
//!   at the default step of the stress.
//! - `midpoint-steps`: the midpoint step doubled from 1.5·10⁻³ to 2.4·10⁻², and the reference
//!   simulator's scheme, against midpoint at 7.5·10⁻⁴: the largest step as accurate as that
//!   scheme, stress by stress.
//! - `stiffness`: k_n halved and doubled against the default. A new stiffness starts from the
//!   default's overlaps, far from its own, so give it a `SETTLE` to relax (0.1 strain leaves
//!   part of the relaxation in the window, 0.3 less; the pairing weakens as it grows).
//!
//! `cargo run --release -p suspension --example scheme_pairs -- SET DIM N PHI STRESS [WINDOWS]
//! [WINDOW] [SPACING] [TRANSIENT] [SEED] [SETTLE]`, e.g. `... -- schemes 2 500 0.78 10 10 0.1
//! 0.2 0.5 1 0`.

use suspension::config::DEFAULT_DISP_MAX;
use suspension::space::Space;
use suspension::{Config, Dim2, Dim3, Event, Guards, Integrator, Simulation};

/// A row: its name and how it changes the set's base configuration (see `main`).
struct Row {
    name: &'static str,
    apply: fn(&mut Config),
}

const SCHEMES: [Row; 6] = [
    Row {
        name: "explicit, dt_stability 0.25",
        apply: |c| {
            c.implicit_springs = false;
            c.dt_stability = 0.25;
        },
    },
    Row {
        name: "explicit, dt_stability 0.5",
        apply: |c| c.implicit_springs = false,
    },
    Row {
        name: "implicit, disp_max 5e-4",
        apply: |c| c.disp_max = Some(5e-4),
    },
    Row {
        name: "implicit, disp_max 1e-3 (default)",
        apply: |_| {},
    },
    Row {
        name: "implicit, disp_max 3e-3",
        apply: |c| c.disp_max = Some(3e-3),
    },
    Row {
        name: "implicit, disp_max 1e-2",
        apply: |c| c.disp_max = Some(1e-2),
    },
];

/// The accuracy knob against the converged explicit scheme, with the reference simulator's
/// own scheme (explicit springs with the step set by `disp_max` = 10⁻³ alone, no stability cap)
/// as the bar a tolerance must meet. The implicit rows are the step bounds T/c of tolerances
/// T = 10⁻³, 3·10⁻³, 10⁻², 2·10⁻² under a model with one constant per dimension (c = 2.3 in
/// 2D, 0.8 in 3D), the steps of the committed tables that calibrated today's model.
const TOLERANCES: [Row; 6] = [
    Row {
        name: "explicit, dt_stability 0.25",
        apply: |c| {
            c.implicit_springs = false;
            c.dt_stability = 0.25;
        },
    },
    Row {
        name: "LF_DEM's scheme: explicit, disp_max 1e-3, no stability cap",
        apply: |c| {
            c.implicit_springs = false;
            c.dt_stability = 1e12;
        },
    },
    Row {
        name: "implicit, disp_max 1e-3/c",
        apply: |c| c.disp_max = Some(1e-3 / calibration_constant(c.dim)),
    },
    Row {
        name: "implicit, disp_max 3e-3/c",
        apply: |c| c.disp_max = Some(3e-3 / calibration_constant(c.dim)),
    },
    Row {
        name: "implicit, disp_max 1e-2/c",
        apply: |c| c.disp_max = Some(1e-2 / calibration_constant(c.dim)),
    },
    Row {
        name: "implicit, disp_max 2e-2/c",
        apply: |c| c.disp_max = Some(2e-2 / calibration_constant(c.dim)),
    },
];

/// The per-dimension constant of the tolerance rows' steps (see [`TOLERANCES`]).
fn calibration_constant(dim: usize) -> f64 {
    if dim == 2 {
        2.3
    } else {
        0.8
    }
}

/// A row: the midpoint integrator at `disp_max` `$d`.
macro_rules! midpoint_row {
    ($d:literal) => {
        Row {
            name: concat!("midpoint, disp_max ", stringify!($d)),
            apply: |c| {
                c.integrator = Integrator::Midpoint;
                c.disp_max = Some($d);
            },
        }
    };
}

/// The second-order integrators against the converged explicit scheme, with the euler default
/// and the reference simulator's scheme for the accuracy and the cost to beat.
const INTEGRATORS: [Row; 10] = [
    Row {
        name: "explicit, dt_stability 0.25",
        apply: |c| {
            c.implicit_springs = false;
            c.dt_stability = 0.25;
        },
    },
    Row {
        name: "LF_DEM's scheme: explicit, disp_max 1e-3, no stability cap",
        apply: |c| {
            c.implicit_springs = false;
            c.dt_stability = 1e12;
        },
    },
    Row {
        name: "euler, implicit, disp_max 1e-3 (default)",
        apply: |_| {},
    },
    Row {
        name: "heun, disp_max 1e-3",
        apply: |c| c.integrator = Integrator::Heun,
    },
    Row {
        name: "heun, disp_max 3e-3",
        apply: |c| {
            c.integrator = Integrator::Heun;
            c.disp_max = Some(3e-3);
        },
    },
    Row {
        name: "heun, disp_max 1e-2",
        apply: |c| {
            c.integrator = Integrator::Heun;
            c.disp_max = Some(1e-2);
        },
    },
    Row {
        name: "heun, disp_max 3e-2",
        apply: |c| {
            c.integrator = Integrator::Heun;
            c.disp_max = Some(3e-2);
        },
    },
    midpoint_row!(3e-3),
    midpoint_row!(1e-2),
    midpoint_row!(3e-2),
];

/// Step halving of the midpoint scheme itself, for states beyond those the explicit reference
/// can afford (its step shrinks with the stiffness, k_n ∝ σ̃): the reference is midpoint at a
/// quarter of the default step. A second-order scheme's error falls 4× per halving, so the
/// reference's own is 1/16 of the default row's and the paired difference of the default row
/// measures its error to within that.
const HALVING: [Row; 4] = [
    midpoint_row!(7.5e-4),
    midpoint_row!(1.5e-3),
    Row {
        name: "midpoint, disp_max 3e-3 (default)",
        apply: |c| {
            c.integrator = Integrator::Midpoint;
            c.disp_max = Some(3e-3);
        },
    },
    midpoint_row!(6e-3),
];

/// Where the conjugate-gradient solves stop (3D's `sparsified` solve): the reference stops at
/// a relative residual of 10⁻¹², whose runs equal the direct solve's to a summary's digits.
/// A row of [`CG`]: the sparsified solve stopping at relative residual `$t`.
macro_rules! cg_row {
    ($t:literal) => {
        Row {
            name: concat!("cg_tolerance ", stringify!($t)),
            apply: |c| {
                c.cg_tolerance = $t;
                c.predictor_cg_tolerance = $t;
            },
        }
    };
}

const CG: [Row; 8] = [
    cg_row!(1e-12),
    cg_row!(1e-10),
    cg_row!(1e-8),
    cg_row!(1e-7),
    cg_row!(1e-6),
    cg_row!(1e-5),
    cg_row!(1e-4),
    cg_row!(1e-3),
];

/// A row of [`PREDICTOR`]: the first stage of a midpoint step stopping at `$t`.
macro_rules! predictor_row {
    ($t:literal) => {
        Row {
            name: concat!("predictor_cg_tolerance ", stringify!($t)),
            apply: |c| c.predictor_cg_tolerance = $t,
        }
    };
}

/// Where the first stage of a midpoint step stops its conjugate gradients (everything else at
/// the default `cg_tolerance` 10⁻⁶), against [`CG`]'s reference.
const PREDICTOR: [Row; 6] = [
    cg_row!(1e-12),
    cg_row!(1e-6),
    predictor_row!(1e-4),
    predictor_row!(1e-3),
    predictor_row!(1e-2),
    predictor_row!(1e-1),
];

/// The midpoint step's error as it doubles, against midpoint at a quarter of the default step
/// (as [`HALVING`]), beside the reference simulator's scheme measured against the same
/// reference: at each stress, the largest step whose error is no larger than that scheme's.
const MIDPOINT_STEPS: [Row; 7] = [
    midpoint_row!(7.5e-4),
    Row {
        name: "LF_DEM's scheme: explicit, euler, disp_max 1e-3, no stability cap",
        apply: |c| {
            c.implicit_springs = false;
            c.integrator = Integrator::Euler;
            c.disp_max = Some(1e-3);
            c.dt_stability = 1e12;
        },
    },
    midpoint_row!(1.5e-3),
    midpoint_row!(3e-3),
    midpoint_row!(6e-3),
    midpoint_row!(1.2e-2),
    midpoint_row!(2.4e-2),
];

const STIFFNESS: [Row; 3] = [
    Row {
        name: "k_n default",
        apply: |_| {},
    },
    Row {
        name: "k_n × 0.5",
        apply: |c| c.kn_per_stress *= 0.5,
    },
    Row {
        name: "k_n × 2",
        apply: |c| c.kn_per_stress *= 2.0,
    },
];

/// What one window of one row measured.
#[derive(Clone)]
struct Window {
    viscosity: f64,
    frictional: f64,
    steps: u64,
    /// Evaluations (velocity solves of both right-hand sides): steps × stages.
    evaluations: u64,
    seconds: f64,
    /// Why the row's step failed, if it did.
    failure: Option<String>,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage =
        "usage: scheme_pairs schemes|stiffness|tolerance|integrators|halving|cg|predictor|midpoint-steps DIM N \
                 PHI STRESS \
                 [WINDOWS] [WINDOW] [SPACING] [TRANSIENT] [SEED] [SETTLE]";
    let rows: &[Row] = match args.first().map(String::as_str) {
        Some("schemes") if args.len() >= 5 => &SCHEMES,
        Some("stiffness") if args.len() >= 5 => &STIFFNESS,
        Some("tolerance") if args.len() >= 5 => &TOLERANCES,
        Some("integrators") if args.len() >= 5 => &INTEGRATORS,
        Some("halving") if args.len() >= 5 => &HALVING,
        Some("cg") if args.len() >= 5 => &CG,
        Some("predictor") if args.len() >= 5 => &PREDICTOR,
        Some("midpoint-steps") if args.len() >= 5 => &MIDPOINT_STEPS,
        _ => {
            eprintln!("{usage}");
            std::process::exit(2);
        }
    };
    let num = |k: usize, default: f64| -> f64 {
        args.get(k).map_or(default, |a| {
            a.parse()
                .unwrap_or_else(|_| panic!("argument {} ({a}) is not a number\n{usage}", k + 1))
        })
    };
    // The sets measured before the midpoint step became the default keep the base they were
    // measured on, Euler at disp_max 10⁻³: their rows change only what they name.
    let euler_base = matches!(
        args[0].as_str(),
        "schemes" | "stiffness" | "tolerance" | "integrators"
    );
    // The first stage's rule is measured at the step the default takes at the stress; the
    // sets measured before it had its own stopping rule solve the first stage like the second.
    let predictor_set = args[0] == "predictor";
    let (integrator, disp_max) = if euler_base {
        (Integrator::Euler, Some(1e-3))
    } else if predictor_set {
        (Config::default().integrator, None)
    } else {
        (Config::default().integrator, Some(DEFAULT_DISP_MAX))
    };
    let predictor_cg_tolerance = if predictor_set {
        Config::default().predictor_cg_tolerance
    } else {
        Config::default().cg_tolerance
    };
    let config = Config {
        integrator,
        disp_max,
        predictor_cg_tolerance,
        dim: num(1, 2.0) as usize,
        particles: num(2, 500.0) as usize,
        phi: num(3, 0.78),
        stress: Some(num(4, 10.0)),
        seed: num(9, 1.0) as u64,
        ..Config::default()
    };
    let plan = Plan {
        windows: num(5, 10.0) as usize,
        window: num(6, 0.1),
        spacing: num(7, 0.2),
        transient: num(8, 0.5),
        settle: num(10, 0.0),
    };
    if config.dim == 2 {
        compare::<Dim2>(&config, rows, &plan);
    } else {
        compare::<Dim3>(&config, rows, &plan);
    }
}

/// Where the windows are.
struct Plan {
    windows: usize,
    window: f64,
    spacing: f64,
    transient: f64,
    settle: f64,
}

fn compare<S: Space>(config: &Config, rows: &[Row], plan: &Plan) {
    let stress = config.stress.expect("stress control");
    println!(
        "{}D N = {}, φ = {}, σ̃ = {stress}, seed {}: {} windows of {} strain after {} to settle, \
         every {} from strain {}",
        S::DIM,
        config.particles,
        config.phi,
        config.seed,
        plan.windows,
        plan.window,
        plan.settle,
        plan.spacing,
        plan.transient
    );
    let record = std::env::var_os("SCHEME_PAIRS_RECORD").map(std::path::PathBuf::from);
    let done = record.as_deref().map(read_record).unwrap_or_default();
    let mut base = Simulation::<S>::new(config).expect("initial configuration");
    shear(&mut base, plan.transient);
    let mut table = vec![Vec::new(); rows.len()];
    for w in 0..plan.windows {
        let start = base.strain();
        let mut line = format!("window {w} (strain {start:.2}), η_r [while settling]:");
        let recorded: Vec<&Window> = (0..rows.len()).filter_map(|k| done.get(&(w, k))).collect();
        if recorded.len() == rows.len() {
            // Measured by an earlier session (the runs are deterministic): only the base run
            // moves on.
            for (k, m) in recorded.into_iter().enumerate() {
                line += &format!(" {:.1}", m.viscosity);
                table[k].push(m.clone());
            }
            println!("{line} (recorded)");
            shear(&mut base, start + plan.spacing);
            continue;
        }
        for (k, row) in rows.iter().enumerate() {
            let mut c = config.clone();
            (row.apply)(&mut c);
            let mut sim = base.branch(&c).expect("the base run's state");
            if plan.settle > 0.0 {
                let settling = shear(&mut sim, start + plan.settle);
                line += &format!(" [{:.1}]", settling.viscosity);
            }
            let m = shear(&mut sim, start + plan.settle + plan.window);
            match m.failure {
                Some(ref why) => line += &format!(" unstable({why})"),
                None => line += &format!(" {:.1}", m.viscosity),
            }
            table[k].push(m);
        }
        println!("{line}");
        if let Some(path) = &record {
            append_record(path, w, &table);
        }
        shear(&mut base, start + plan.spacing);
    }
    println!(
        "\nrow | mean η_r | mean frictional fraction | steps/strain | solves/strain | s/strain | \
         paired η_r difference vs the first row: mean ± s.e. | median"
    );
    let reference = &table[0];
    for (row, windows) in rows.iter().zip(&table) {
        let n = windows.len() as f64;
        let mean = |f: &dyn Fn(&Window) -> f64| windows.iter().map(f).sum::<f64>() / n;
        let d: Vec<f64> = windows
            .iter()
            .zip(reference)
            .map(|(a, r)| a.viscosity / r.viscosity - 1.0)
            .collect();
        let dm = d.iter().sum::<f64>() / n;
        let se = (d.iter().map(|x| (x - dm).powi(2)).sum::<f64>() / (n - 1.0).max(1.0) / n).sqrt();
        // A jamming-like event inside a window can part the trajectories there and then; the
        // median is not carried by such windows.
        let mut sorted = d.clone();
        sorted.sort_by(f64::total_cmp);
        let k = sorted.len() / 2;
        let median = if sorted.len() % 2 == 1 {
            sorted[k]
        } else {
            0.5 * (sorted[k - 1] + sorted[k])
        };
        println!(
            "{} | {:.1} | {:.3} | {:.0} | {:.0} | {:.1} | {} % ± {} % | {} %",
            row.name,
            mean(&|m| m.viscosity),
            mean(&|m| m.frictional),
            mean(&|m| m.steps as f64) / plan.window,
            mean(&|m| m.evaluations as f64) / plan.window,
            mean(&|m| m.seconds) / plan.window,
            percent(dm),
            percent(se).trim_start_matches('+'),
            percent(median)
        );
    }
}

/// A relative difference in percent, to two decimals, or to two digits where it is smaller
/// (settings that differ by round-off, such as the CG stopping rule, would all read 0.00).
fn percent(x: f64) -> String {
    let p = 100.0 * x;
    if p == 0.0 || p.abs() >= 0.01 {
        format!("{p:+.2}")
    } else {
        format!("{p:+.1e}")
    }
}

/// Shears to strain `end`; η_r = σ̃ Δt / Δγ and the time-averaged frictional fraction of the
/// contacts over the way.
/// With `SCHEME_PAIRS_RECORD=FILE`, every finished window's measurements are appended to FILE
/// (`W K viscosity frictional steps seconds evaluations` per row), and a rerun with the same arguments
/// and FILE skips the windows it holds: a comparison of hours survives a killed session.
fn read_record(path: &std::path::Path) -> std::collections::HashMap<(usize, usize), Window> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut out = std::collections::HashMap::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        let parsed = (|| {
            Some((
                (f.first()?.parse().ok()?, f.get(1)?.parse().ok()?),
                Window {
                    viscosity: f.get(2)?.parse().ok()?,
                    frictional: f.get(3)?.parse().ok()?,
                    steps: f.get(4)?.parse().ok()?,
                    seconds: f.get(5)?.parse().ok()?,
                    // Records of one-stage rows written before the column: one per step.
                    evaluations: f
                        .get(6)
                        .map_or(f.get(4)?.parse().ok(), |e| e.parse().ok())?,
                    failure: None,
                },
            ))
        })();
        if let (Some((key, w)), 6 | 7) = (parsed, f.len()) {
            out.insert(key, w);
        }
    }
    out
}

/// Appends window `w` of every row (the last entry of each) to the record.
fn append_record(path: &std::path::Path, w: usize, table: &[Vec<Window>]) {
    use std::io::Write;
    let mut text = String::new();
    for (k, windows) in table.iter().enumerate() {
        if let Some(m) = windows.last().filter(|m| m.failure.is_none()) {
            text += &format!(
                "{w} {k} {} {} {} {} {}\n",
                m.viscosity, m.frictional, m.steps, m.seconds, m.evaluations
            );
        }
    }
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .expect("the record file can be written");
    f.write_all(text.as_bytes())
        .and_then(|()| f.sync_data())
        .expect("the record file can be written");
}

/// A row whose step fails (an explicit step beyond its stability) reports the failure and a
/// NaN viscosity instead of ending the comparison.
fn shear<S: Space>(sim: &mut Simulation<S>, end: f64) -> Window {
    let clock = std::time::Instant::now();
    let (g0, t0, s0) = (sim.strain(), sim.time(), sim.steps());
    let stages = match sim.config().integrator {
        Integrator::Euler => 1,
        Integrator::Heun | Integrator::Midpoint => 2,
    };
    let failed = |sim: &Simulation<S>, e: suspension::SimError| Window {
        viscosity: f64::NAN,
        frictional: f64::NAN,
        steps: sim.steps() - s0,
        evaluations: stages * (sim.steps() - s0),
        seconds: clock.elapsed().as_secs_f64(),
        failure: Some(e.to_string()),
    };
    // Time-weighted fraction of frictional contacts, each state's over the step from it.
    let (mut frictional_time, mut fraction, mut before) = (0.0, 0.0, 0.0);
    let sheared = sim.advance_to(
        end,
        std::iter::empty(),
        &mut Guards::default(),
        |s, event| {
            match event {
                Event::Computed => {
                    let contacts = s.state().contacts.len();
                    fraction = if contacts == 0 {
                        0.0
                    } else {
                        s.state().frictional() as f64 / contacts as f64
                    };
                    before = s.time();
                }
                Event::Stepped { .. } => frictional_time += fraction * (s.time() - before),
                Event::Frame => {}
            }
            Ok::<(), suspension::SimError>(())
        },
    );
    if let Err(e) = sheared {
        return failed(sim, e);
    }
    let elapsed = sim.time() - t0;
    Window {
        viscosity: sim.config().stress.unwrap_or(f64::NAN) * elapsed / (sim.strain() - g0),
        frictional: frictional_time / elapsed.max(1e-300),
        steps: sim.steps() - s0,
        evaluations: stages * (sim.steps() - s0),
        seconds: clock.elapsed().as_secs_f64(),
        failure: None,
    }
}
