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
/// The `suspension` simulator, run in this process.
#[derive(Clone, Debug, Default)]
pub struct SuspensionSimulator;

/// The simulator configuration of a state point.
pub fn suspension_config(
    point: &StatePoint,
    settings: &SweepSettings,
) -> anyhow::Result<suspension::Config> {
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
        integrator: settings.integrator,
        ..suspension::Config::default()
    };
    let mut config = suspension::Config {
        // A sweep that names no step ran (and runs) Euler's default step; one with a
        // second-order integrator names its step (presets.rs).
        disp_max: Some(
            settings
                .disp_max
                .unwrap_or(suspension::config::EULER_DISP_MAX),
        ),
        ..config
    };
    if let Some(t) = settings.tolerance {
        if settings.disp_max.is_some() {
            anyhow::bail!("give either a tolerance or disp_max, not both");
        }
        config.set_tolerance(t, Some(settings.integrator))?;
    }
    config.validate()?;
    // Refused before any point runs: each would simulate, then have no frame to average.
    anyhow::ensure!(
        settings.transient <= settings.strain,
        "transient {} is beyond the strain {}: no frame would be averaged",
        settings.transient,
        settings.strain
    );
    Ok(config)
}

impl Simulator for SuspensionSimulator {
    fn describe(&self, settings: &SweepSettings) -> String {
        format!(
            "suspension {} (fidelity `{}`{}; Critical Load Model, mu = 1{}{}), strain {}, frames every {}",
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
            match settings.integrator {
                suspension::Integrator::Euler => String::new(),
                other => format!("; integrator {}", other.as_str()),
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
    ) -> anyhow::Result<SimOutcome> {
        let config = suspension_config(point, settings)?;
        // The bar follows the frames; `progress` borrows, the callback must not, so the strain
        // goes through a shared cell read by this thread.
        let strain = std::sync::Arc::new(std::sync::Mutex::new(None::<f64>));
        let seen = strain.clone();
        let opts = suspension::RunOptions {
            on_frame: Some(std::sync::Arc::new(move |g| {
                *seen.lock().unwrap_or_else(|e| e.into_inner()) = Some(g);
            })),
            ..Default::default()
        };
        let done = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|s| {
            s.spawn(|| {
                while !done.load(std::sync::atomic::Ordering::Relaxed) {
                    if let Some(g) = *strain.lock().unwrap_or_else(|e| e.into_inner()) {
                        progress(g);
                    }
                    std::thread::sleep(std::time::Duration::from_millis(200));
                }
            });
            let r = suspension::folder::RunFolder::new(run_dir).run_or_resume(&config, &opts);
            done.store(true, std::sync::atomic::Ordering::Relaxed);
            let summary = r?;
            match summary.outcome {
                suspension::RunOutcome::Finished => Ok(SimOutcome::Finished),
                suspension::RunOutcome::Jammed => Ok(SimOutcome::Jammed {
                    strain: summary.strain,
                }),
                suspension::RunOutcome::Stopped => Err(anyhow::anyhow!(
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
        // A sweep that names no step runs Euler's step, as sweeps always have (the
        // simulator's own default is the midpoint step).
        let default = suspension_config(&point, &settings).unwrap();
        assert_eq!(default.disp_max_value(), suspension::config::EULER_DISP_MAX);
        assert_eq!(default.integrator, suspension::Integrator::Euler);
        settings.disp_max = Some(3e-3);
        assert_eq!(
            suspension_config(&point, &settings)
                .unwrap()
                .disp_max_value(),
            3e-3
        );
        assert!(SuspensionSimulator
            .describe(&settings)
            .contains("disp_max 0.003"));
        settings.disp_max = Some(-1.0);
        let err = suspension_config(&point, &settings)
            .unwrap_err()
            .to_string();
        assert!(err.contains("disp_max"), "{err}");
    }
}
