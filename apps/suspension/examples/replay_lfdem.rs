//! Starts our simulator from the first frame of an LF_DEM run and shears it as far as that run
//! went, with LF_DEM's parameters, then compares the shear-rate histories and η_r.
//!
//! `cargo run --release -p suspension --example replay_lfdem -- DIR STRESS KN_PER_STRESS
//! [FROM_STRAIN] [INTEGRATOR]` with DIR an LF_DEM folder (its `par_`, `int_` and `data_` files), STRESS the
//! run's σ̃ and KN_PER_STRESS its `kn = …s` value (1000 for the 2D sample, 100 for the 3D
//! one); η_r is averaged from FROM_STRAIN (default 0.3) on; ours steps with INTEGRATOR at
//! the default `disp_max`, or with the simulator's default scheme. The contact relaxation
//! time is the sample's `1e-1kn`, t_r = 0.1/k_n.

use std::f64::consts::PI;
use std::path::PathBuf;

use graph_persistence::PeriodicBox;
use suspension::lfdem::{find_runs, read_run};
use suspension::{Config, Dim2, Dim3, Event, Guards, SimError, Simulation, Space};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!("usage: replay_lfdem DIR STRESS KN_PER_STRESS [FROM_STRAIN] [INTEGRATOR]");
        std::process::exit(2);
    }
    let dir = PathBuf::from(&args[0]);
    let stress: f64 = args[1].parse().expect("STRESS");
    let kn_per_stress: f64 = args[2].parse().expect("KN_PER_STRESS");
    let from: f64 = args.get(3).map_or(0.3, |a| a.parse().expect("FROM_STRAIN"));
    let run = find_runs(&dir).expect("an LF_DEM folder").remove(0);
    let frames = read_run(&run).expect("readable LF_DEM frames");
    let first = &frames[0];
    let data = std::fs::read_to_string(run.data.as_ref().expect("a data_ file")).unwrap();
    // data_ columns: 2 strain, 3 shear rate.
    let lf: Vec<(f64, f64)> = data
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            (v[1], v[2])
        })
        .collect();
    let end = lf.last().unwrap().0;
    let kn = kn_per_stress * stress / (6.0 * PI);
    let mut config = Config {
        dim: first.dim,
        particles: first.radii.len(),
        stress: Some(stress),
        kn: Some(kn),
        relaxation_time: 0.1 / kn,
        ..Config::default()
    };
    if let Some(a) = args.get(4) {
        config.integrator =
            clap::ValueEnum::from_str(a, true).expect("INTEGRATOR: euler|heun|midpoint");
    }
    println!(
        "{}: {}D N = {}, σ̃ = {stress}, k_n = {kn:.3}, t_r = {:.3e}, strain 0 → {end}",
        run.name,
        first.dim,
        first.radii.len(),
        config.relaxation_time
    );
    let ours = if first.dim == 2 {
        replay::<Dim2>(&config, first, end)
    } else {
        replay::<Dim3>(&config, first, end)
    };
    println!("strain | LF_DEM γ̇ | ours γ̇");
    let mut k = 0;
    for &(s, rate) in lf.iter().filter(|(s, _)| (s * 10.0).round() == s * 10.0) {
        while k + 1 < ours.len() && ours[k].0 < s - 1e-9 {
            k += 1;
        }
        println!("{s:.2} | {rate:.4} | {:.4}", ours[k].1);
    }
    // Both series are sampled evenly in strain: the time average σ̃⟨1/γ̇⟩, as the run summary.
    let viscosity = |v: &[(f64, f64)]| {
        suspension::output::stress_controlled_viscosity(
            stress,
            v.iter().filter(|(s, _)| *s > from).map(|p| p.1),
        )
    };
    let (a, b) = (viscosity(&lf), viscosity(&ours));
    println!(
        "η_r = σ̃⟨1/γ̇⟩ over strain {from}–{end}: LF_DEM {a:.1}, ours {b:.1} ({:+.1} %)",
        100.0 * (b / a - 1.0)
    );
}

/// Shears from the frame to `end` (by the configured integrator), returning `(strain, γ̇)`
/// every 0.01 strain.
fn replay<S: Space>(config: &Config, frame: &suspension::Frame, end: f64) -> Vec<(f64, f64)> {
    let l = frame.box_lengths;
    let bx = if frame.dim == 2 {
        PeriodicBox::new_2d(l[0], l[1])
    } else {
        PeriodicBox::new_3d(l[0], l[1], l[2])
    }
    .expect("the frame's box");
    let positions = frame.positions.iter().map(|&p| S::from3(p)).collect();
    let mut sim = Simulation::<S>::from_parts(
        config,
        frame.radii.clone(),
        positions,
        None,
        bx,
        frame.strain,
        0.0,
        0,
        Vec::new(),
    )
    .expect("a valid start");
    let clock = std::time::Instant::now();
    let mut out = Vec::new();
    let every_hundredth = std::iter::successors(Some(0.0), |s| Some(s + 0.01));
    sim.advance_to(end, every_hundredth, &mut Guards::default(), |s, event| {
        if event == Event::Frame {
            out.push((s.strain(), s.state().rate));
        }
        Ok::<(), SimError>(())
    })
    .expect("a stable step");
    eprintln!(
        "{} steps in {:.1} s",
        sim.steps(),
        clock.elapsed().as_secs_f64()
    );
    out
}
