//! Paired comparison of time-integration schemes from the same states: is the implicit-spring
//! default biased in the thickened (chaotic) regime, where single long runs of two schemes
//! differ by their run-to-run spread?
//!
//! One default run is sheared past a transient; from each of `WINDOWS` states along it (every
//! `SPACING` strain) every scheme is run for `WINDOW` strain. Over a window shorter than the
//! trajectories take to part, the schemes see the same particles, so the window-by-window
//! differences of η_r = σ̃ Δt / Δγ measure the schemes, not the chaos. The reference is the
//! explicit scheme at half its stability step. Two rows change the contact stiffness instead
//! of the scheme: whether the default k_n is stiff enough is the same kind of question.
//!
//! `cargo run --release -p suspension --example scheme_pairs -- DIM N PHI STRESS [WINDOWS]
//! [WINDOW] [SPACING] [TRANSIENT] [SEED]`, e.g. `... -- 2 500 0.78 10 12 0.05 0.15 0.5 1`.

use suspension::space::Space;
use suspension::{Config, Dim2, Dim3, Simulation};

/// A scheme: its name and how it changes the default configuration.
struct Scheme {
    name: &'static str,
    apply: fn(&mut Config),
}

const SCHEMES: [Scheme; 7] = [
    Scheme {
        name: "explicit, dt_stability 0.25",
        apply: |c| {
            c.implicit_springs = false;
            c.dt_stability = 0.25;
        },
    },
    Scheme {
        name: "explicit, dt_stability 0.5",
        apply: |c| c.implicit_springs = false,
    },
    Scheme {
        name: "implicit, disp_max 5e-4",
        apply: |c| c.disp_max = 5e-4,
    },
    Scheme {
        name: "implicit, disp_max 1e-3 (default)",
        apply: |_| {},
    },
    Scheme {
        name: "implicit, disp_max 3e-3",
        apply: |c| c.disp_max = 3e-3,
    },
    // Not schemes but the model's stiffness: the windows start from the default's overlaps,
    // which relax to the new stiffness within a small fraction of the window.
    Scheme {
        name: "implicit, k_n × 0.5",
        apply: |c| c.kn_per_stress *= 0.5,
    },
    Scheme {
        name: "implicit, k_n × 2",
        apply: |c| c.kn_per_stress *= 2.0,
    },
];

/// What one window of one scheme measured.
#[derive(Clone, Copy, Default)]
struct Window {
    viscosity: f64,
    frictional: f64,
    steps: u64,
    seconds: f64,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 4 {
        eprintln!(
            "usage: scheme_pairs DIM N PHI STRESS [WINDOWS] [WINDOW] [SPACING] [TRANSIENT] [SEED]"
        );
        std::process::exit(2);
    }
    let num = |k: usize, default: f64| -> f64 {
        args.get(k).map_or(default, |a| {
            a.parse()
                .unwrap_or_else(|_| panic!("argument {} ({a}) is not a number", k + 1))
        })
    };
    let config = Config {
        dim: num(0, 2.0) as usize,
        particles: num(1, 500.0) as usize,
        phi: num(2, 0.78),
        stress: Some(num(3, 10.0)),
        seed: num(8, 1.0) as u64,
        ..Config::default()
    };
    let windows = num(4, 12.0) as usize;
    let window = num(5, 0.05);
    let spacing = num(6, 0.15);
    let transient = num(7, 0.5);
    if config.dim == 2 {
        compare::<Dim2>(&config, windows, window, spacing, transient);
    } else {
        compare::<Dim3>(&config, windows, window, spacing, transient);
    }
}

fn compare<S: Space>(config: &Config, windows: usize, window: f64, spacing: f64, transient: f64) {
    let stress = config.stress.expect("stress control");
    println!(
        "{}D N = {}, φ = {}, σ̃ = {stress}, seed {}: {windows} windows of {window} strain, \
         every {spacing} from strain {transient}",
        S::DIM,
        config.particles,
        config.phi,
        config.seed
    );
    let mut base = Simulation::<S>::new(config).expect("initial configuration");
    shear(&mut base, transient);
    let mut table = vec![Vec::new(); SCHEMES.len()];
    for w in 0..windows {
        let start = base.strain;
        let mut line = format!("window {w} (strain {start:.2}):");
        for (k, scheme) in SCHEMES.iter().enumerate() {
            let mut c = config.clone();
            (scheme.apply)(&mut c);
            let mut sim = Simulation::<S>::from_parts(
                &c,
                base.radii.clone(),
                base.positions.clone(),
                Some(base.orientations.clone()),
                base.box0,
                base.strain,
                base.time,
                base.step,
                base.memory.clone(),
            )
            .expect("the base run's state");
            let m = shear(&mut sim, start + window);
            line += &format!(" {:.1}", m.viscosity);
            table[k].push(m);
        }
        println!("{line}");
        shear(&mut base, start + spacing);
    }
    let reference = &table[0];
    println!(
        "\nscheme | mean η_r | mean frictional fraction | steps/strain | s/strain | \
         paired η_r difference vs the first row (mean ± s.e.)"
    );
    for (scheme, rows) in SCHEMES.iter().zip(&table) {
        let n = rows.len() as f64;
        let mean = |f: &dyn Fn(&Window) -> f64| rows.iter().map(f).sum::<f64>() / n;
        let d: Vec<f64> = rows
            .iter()
            .zip(reference)
            .map(|(a, r)| a.viscosity / r.viscosity - 1.0)
            .collect();
        let dm = d.iter().sum::<f64>() / n;
        let se = (d.iter().map(|x| (x - dm).powi(2)).sum::<f64>() / (n - 1.0).max(1.0) / n).sqrt();
        println!(
            "{} | {:.1} | {:.3} | {:.0} | {:.1} | {:+.2} % ± {:.2} %",
            scheme.name,
            mean(&|m| m.viscosity),
            mean(&|m| m.frictional),
            mean(&|m| m.steps as f64) / window,
            mean(&|m| m.seconds) / window,
            100.0 * dm,
            100.0 * se
        );
    }
}

/// Shears to strain `end`; η_r = σ̃ Δt / Δγ and the time-averaged frictional fraction of the
/// contacts over the way.
fn shear<S: Space>(sim: &mut Simulation<S>, end: f64) -> Window {
    let clock = std::time::Instant::now();
    let (g0, t0, s0) = (sim.strain, sim.time, sim.step);
    let mut frictional_time = 0.0;
    while sim.strain < end - 1e-12 {
        sim.compute().expect("a stable step");
        let contacts = sim.state.contacts.len();
        let fraction = if contacts == 0 {
            0.0
        } else {
            sim.state.frictional() as f64 / contacts as f64
        };
        let dt = sim.choose_dt();
        let before = sim.time;
        sim.advance(dt, Some(end));
        frictional_time += fraction * (sim.time - before);
    }
    let elapsed = sim.time - t0;
    Window {
        viscosity: sim.config.stress.unwrap_or(f64::NAN) * elapsed / (sim.strain - g0),
        frictional: frictional_time / elapsed.max(1e-300),
        steps: sim.step - s0,
        seconds: clock.elapsed().as_secs_f64(),
    }
}
