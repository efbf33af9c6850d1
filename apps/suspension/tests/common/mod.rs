//! Helpers shared by the simulator's integration tests: a small scene, temporary run
//! directories, a run's frames, and the step loops (through `Simulation::advance_to`).

// Each test binary uses its own subset.
#![allow(dead_code)]

use std::fs;
use std::path::{Path, PathBuf};
use suspension::space::Space;
use suspension::{frames_io, Config, Event, Fidelity, Frame, Guards, SimError, Simulation};

/// A stress-controlled scene at `fidelity` (seed 11, end strain 0.1).
pub fn scene(dim: usize, n: usize, phi: f64, stress: f64, fidelity: Fidelity) -> Config {
    Config {
        dim,
        particles: n,
        phi,
        stress: Some(stress),
        strain: 0.1,
        seed: 11,
        fidelity,
        ..Config::default()
    }
}

/// A fresh directory for `name` in the system's temporary one, unique to the test binary.
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("suspension-test-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    d
}

/// The frames of the run in `dir`.
pub fn frames(dir: &Path) -> Vec<Frame> {
    frames_io::read_run(&dir.join("frames")).unwrap()
}

/// `n ≥ 1` steps by the configured integrator, calling `check` after every compute.
pub fn steps<S: Space>(sim: &mut Simulation<S>, n: usize, mut check: impl FnMut(&Simulation<S>)) {
    let mut guards = Guards {
        max_steps: Some(n as u64),
        ..Guards::default()
    };
    sim.advance_to(
        f64::INFINITY,
        std::iter::empty(),
        &mut guards,
        |s, event| {
            if event == Event::Computed {
                check(s);
            }
            Ok::<(), SimError>(())
        },
    )
    .unwrap();
}

/// Shears to strain `end`, landing there, by the configured integrator.
pub fn shear_to<S: Space>(sim: &mut Simulation<S>, end: f64) {
    sim.advance_to(end, std::iter::empty(), &mut Guards::default(), |_, _| {
        Ok::<(), SimError>(())
    })
    .unwrap();
}
