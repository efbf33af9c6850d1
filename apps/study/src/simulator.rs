//! The real simulator behind the sweep's [`Simulator`] interface: `suspension::run` /
//! `suspension::resume` on a per-point run folder.

use crate::sweep::{SimOutcome, Simulator, StatePoint, SweepSettings};
use std::path::Path;

/// The simulator the command line uses.
pub fn default_simulator() -> SuspensionSimulator {
    SuspensionSimulator
}

/// The real simulator (`suspension::run` / `suspension::resume`) behind the sweep's
/// [`Simulator`] interface.
///
/// The simulator has no progress callback, so the current strain is read from the last row of
/// the run's `rheology.csv` about once a second while it runs.
#[derive(Clone, Debug, Default)]
pub struct SuspensionSimulator;

/// Current strain of a run folder from the last row of its `rheology.csv` (0 when none).
pub fn current_strain(run_dir: &Path) -> f64 {
    std::fs::read_to_string(run_dir.join("rheology.csv"))
        .ok()
        .and_then(|t| {
            t.lines()
                .rev()
                .find(|l| !l.trim().is_empty() && !l.starts_with("strain") && !l.starts_with('#'))
                .and_then(|l| l.split(',').next().and_then(|s| s.trim().parse().ok()))
        })
        .unwrap_or(0.0)
}

/// The simulator configuration of a state point.
pub fn suspension_config(
    point: &StatePoint,
    settings: &SweepSettings,
) -> Result<suspension::Config, String> {
    let fidelity = settings.fidelity;
    let config = suspension::Config {
        dim: point.dim,
        particles: point.particles,
        phi: point.phi,
        stress: Some(point.stress),
        rate: None,
        strain: settings.strain,
        frame_every: settings.frame_every,
        seed: point.seed,
        fidelity,
        transient: settings.transient,
        ..suspension::Config::default()
    };
    let mut config = suspension::Config {
        disp_max: settings.disp_max.unwrap_or(config.disp_max),
        ..config
    };
    if let Some(t) = settings.tolerance {
        if settings.disp_max.is_some() {
            return Err("give either a tolerance or disp_max, not both".into());
        }
        config.set_tolerance(t);
    }
    config.validate().map_err(|e| e.to_string())?;
    if settings.transient > settings.strain {
        // Refused before any point runs: each would simulate, then have no frame to average.
        return Err(format!(
            "transient {} is beyond the strain {}: no frame would be averaged",
            settings.transient, settings.strain
        ));
    }
    Ok(config)
}

impl Simulator for SuspensionSimulator {
    fn describe(&self, settings: &SweepSettings) -> String {
        format!(
            "suspension {} (fidelity `{}`{}; Critical Load Model, mu = 1{}), strain {}, frames every {}",
            env!("CARGO_PKG_VERSION"),
            settings.fidelity,
            match settings.fidelity {
                suspension::Fidelity::Drag => ": one-body Stokes drag, no lubrication",
                suspension::Fidelity::Normal => ": drag + squeeze lubrication",
                suspension::Fidelity::Full => ": drag + squeeze, shear and rotation lubrication",
            },
            match (settings.disp_max, settings.tolerance) {
                (Some(d), _) => format!("; disp_max {d}"),
                (None, Some(t)) => format!("; tolerance {t}"),
                (None, None) => String::new(),
            },
            settings.strain,
            settings.frame_every
        )
    }

    fn run(
        &self,
        point: &StatePoint,
        settings: &SweepSettings,
        run_dir: &Path,
        progress: &(dyn Fn(f64) + Sync),
    ) -> Result<SimOutcome, String> {
        let config = suspension_config(point, settings)?;
        let done = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|s| {
            s.spawn(|| {
                while !done.load(std::sync::atomic::Ordering::Relaxed) {
                    progress(current_strain(run_dir));
                    std::thread::sleep(std::time::Duration::from_millis(1000));
                }
            });
            let r = if run_dir.join("run.toml").is_file() {
                suspension::resume(run_dir, false)
            } else {
                suspension::run(&config, run_dir, false)
            };
            done.store(true, std::sync::atomic::Ordering::Relaxed);
            let summary = r.map_err(|e| e.to_string())?;
            match summary.outcome {
                suspension::RunOutcome::Finished => Ok(SimOutcome::Finished),
                suspension::RunOutcome::Jammed => Ok(SimOutcome::Jammed {
                    strain: summary.strain,
                }),
                suspension::RunOutcome::Stopped => Err(format!(
                    "the run stopped at strain {} before its end",
                    summary.strain
                )),
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_bound_of_a_sweep_reaches_the_simulator() {
        let point = StatePoint {
            index: 0,
            dim: 2,
            phi: 0.78,
            stress: 1.0,
            particles: 100,
            seed: 1,
        };
        let mut settings = SweepSettings::default();
        let default = suspension_config(&point, &settings).unwrap().disp_max;
        assert_eq!(default, suspension::Config::default().disp_max);
        settings.disp_max = Some(3e-3);
        assert_eq!(suspension_config(&point, &settings).unwrap().disp_max, 3e-3);
        assert!(SuspensionSimulator
            .describe(&settings)
            .contains("disp_max 0.003"));
        settings.disp_max = Some(-1.0);
        let err = suspension_config(&point, &settings).unwrap_err();
        assert!(err.contains("disp_max"), "{err}");
    }
}
