//! Sweeps over state points: a manifest of points, one folder per point with clear markers, and
//! "run point k of this manifest" as a function (so that a job array can run one point per task).
//!
//! Layout of a sweep folder:
//! ```text
//! DIR/manifest.json             the sweep: settings + the list of state points (index = k)
//! DIR/summary.csv               one row per finished point and convention (written at the end)
//! DIR/points/<name>/point.json  the state point
//! DIR/points/<name>/sim/        the simulator's run folder (frames, rheology.csv, run.toml)
//! DIR/points/<name>/sim.done    marker: the simulation ended (finished or jammed)
//! DIR/points/<name>/jammed      marker: the run shear-jammed (the strain where it did)
//! DIR/points/<name>/network/    `study network` outputs for the point (not for a jammed one)
//! DIR/points/<name>/done        marker: the point is complete (simulation + network, or
//!                               simulation found jammed)
//! DIR/points/<name>/failed      marker with the error message of the last failed attempt
//! ```
//! A point with `done` is never redone; one with `sim.done` only reruns the network; one with a
//! partial `sim/` is resumed by the simulator. A jammed point is a result (η_r infinite: the
//! flow stopped under the imposed stress), not a failure: `summary.csv` gives it one row,
//! `outcome` `jammed`. Its frames past the transient, before the jam, still get a network (the
//! network at jamming); without such frames it gets none.

use crate::network::Measure;
use crate::network::{files, read_averages, run_network, NetworkOptions};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Manifest file name.
pub const MANIFEST: &str = "manifest.json";
/// A point's run folder (a [`suspension::folder::RunFolder`]).
pub const RUN_SUBDIR: &str = "sim";
/// Marker of a finished simulation.
pub const SIM_DONE: &str = "sim.done";
/// Marker of a complete point.
pub const DONE: &str = "done";
/// Marker of a failed attempt (contains the message).
pub const FAILED: &str = "failed";
/// Marker of a jammed simulation (contains the strain where it jammed).
pub const JAMMED: &str = "jammed";

/// One state point of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StatePoint {
    /// Index k in the manifest (stable once assigned).
    pub index: usize,
    /// 2 or 3.
    pub dim: usize,
    /// Packing fraction (area fraction φ_A in 2D).
    pub phi: f64,
    /// Imposed stress σ̃ = σ/σ0.
    pub stress: f64,
    /// Particle count N.
    pub particles: usize,
    /// Random seed of the initial configuration.
    pub seed: u64,
}

impl StatePoint {
    /// Folder name of the point inside `DIR/points/`.
    pub fn dir_name(&self) -> String {
        format!(
            "p{:03}-d{}-phi{}-n{}-s{}",
            self.index, self.dim, self.phi, self.particles, self.stress
        )
    }

    /// Same physical state (ignoring index and seed).
    pub fn same_state(&self, other: &StatePoint) -> bool {
        self.dim == other.dim
            && self.phi == other.phi
            && self.stress == other.stress
            && self.particles == other.particles
    }
}

/// Settings shared by every point of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSettings {
    /// Total strain of each run.
    pub strain: f64,
    /// Strain between frames.
    pub frame_every: f64,
    /// Simulator fidelity.
    pub fidelity: suspension::Fidelity,
    /// Strain dropped from averages as the transient.
    pub transient: f64,
    /// Fill triangles in the persistence computation.
    pub triangles: bool,
    /// Base seed (point k gets `seed + k`).
    pub seed: u64,
    /// The simulator's step bound (`disp_max`), when not its default: the accuracy setting.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disp_max: Option<f64>,
    /// The simulator's accuracy asked as a relative η_r error (`tolerance`), instead of
    /// `disp_max`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// What a 2D stress is divided by when the network's forces are scaled
    /// (apps/study/docs/force-scale): `monolayer-depth` for sweeps run at 2.8× the paper's 2D
    /// stress labels, so that their forces sit on the paper's scale.
    #[serde(default, skip_serializing_if = "is_area")]
    pub force_scale: crate::convert::ForceScale,
    /// The simulator's time integrator: a second-order one is the accurate choice at high
    /// stress (apps/suspension/docs/tolerance); absent in manifests made before it was a
    /// setting, which ran Euler.
    #[serde(default, skip_serializing_if = "is_euler")]
    pub integrator: suspension::Integrator,
}

/// How far a running point has got, and at its recent pace how long the rest of its strain
/// will take (its network afterwards not counted).
pub fn progress(run: &suspension::folder::RunFolder) -> String {
    let strain = run.latest_strain();
    let Some(end) = run.config().ok().map(|c| c.strain) else {
        return format!("strain {strain:.2}");
    };
    match run.recent_pace() {
        Some(pace) if strain < end => format!(
            "strain {strain:.2} of {end}, about {} left",
            human_duration(pace * (end - strain))
        ),
        _ => format!("strain {strain:.2} of {end}"),
    }
}

/// Seconds as "40 s", "12 min", "3.5 h".
fn human_duration(seconds: f64) -> String {
    if seconds < 90.0 {
        format!("{seconds:.0} s")
    } else if seconds < 5400.0 {
        format!("{:.0} min", seconds / 60.0)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}

fn is_euler(integrator: &suspension::Integrator) -> bool {
    *integrator == suspension::Integrator::Euler
}

fn is_area(scale: &crate::convert::ForceScale) -> bool {
    *scale == crate::convert::ForceScale::Area
}

impl Default for SweepSettings {
    fn default() -> Self {
        SweepSettings {
            strain: 20.0,
            frame_every: 0.01,
            fidelity: suspension::Fidelity::Full,
            transient: 1.0,
            triangles: false,
            seed: 1,
            disp_max: None,
            tolerance: None,
            force_scale: crate::convert::ForceScale::Area,
            integrator: suspension::Integrator::Euler,
        }
    }
}

/// The sweep's manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Format version.
    pub version: u32,
    /// Free text: which command made it.
    pub label: String,
    /// Shared settings.
    pub settings: SweepSettings,
    /// The points; `points[k].index == k`.
    pub points: Vec<StatePoint>,
}

/// Why a sweep step failed.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// I/O.
    #[error("{path}: {message}")]
    Io {
        /// Path.
        path: PathBuf,
        /// Message.
        message: String,
    },
    /// The manifest conflicts with the requested sweep.
    #[error("{0}")]
    Manifest(String),
    /// A point index outside the manifest.
    #[error("point {index} is not in the manifest ({count} points)")]
    NoSuchPoint {
        /// Index asked.
        index: usize,
        /// Points in the manifest.
        count: usize,
    },
    /// The simulator failed on a point.
    #[error("point {index} ({name}): simulation failed")]
    Simulation {
        /// Point.
        index: usize,
        /// Its folder name.
        name: String,
        /// What the simulator said.
        #[source]
        source: anyhow::Error,
    },
    /// The network step failed on a point.
    #[error("point {index} ({name}): network failed: {message}")]
    Network {
        /// Point.
        index: usize,
        /// Its folder name.
        name: String,
        /// Message.
        message: String,
    },
    /// Another process runs the point (its lock is live): left to it.
    #[error("point {index} ({name}) is being run by another process ({holder}); left to it")]
    Busy {
        /// Point.
        index: usize,
        /// Its folder name.
        name: String,
        /// The holder, as its lock names it.
        holder: String,
    },
    /// Some points failed (the others completed).
    #[error("{failed} of {total} points failed:\n{messages}")]
    Failures {
        /// Failed points.
        failed: usize,
        /// All points.
        total: usize,
        /// One line per failure.
        messages: String,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SweepError + '_ {
    move |e| SweepError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// How a simulation that did not fail ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SimOutcome {
    /// It reached the sweep's strain.
    Finished,
    /// It shear-jammed at `strain`, short of the sweep's strain: over, with η_r infinite.
    Jammed {
        /// Strain where the flow stopped.
        strain: f64,
    },
}

/// What runs one simulation. The real one drives the `suspension` crate; tests use a stand-in.
pub trait Simulator: Sync {
    /// A one-line description (model, fidelity) written into reports.
    fn describe(&self, settings: &SweepSettings) -> String;
    /// Run the point into `run_dir`, or resume it when `run_dir` holds a partial run (a jammed
    /// one is not continued: it says jammed again). `progress` receives the current strain
    /// from time to time.
    fn run(
        &self,
        point: &StatePoint,
        settings: &SweepSettings,
        run_dir: &Path,
        progress: &(dyn Fn(f64) + Sync),
    ) -> anyhow::Result<SimOutcome>;
}

/// A sweep folder.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// Its root.
    pub dir: PathBuf,
    /// Its manifest.
    pub manifest: Manifest,
}

/// The grid of a sweep: every combination of the lists.
pub fn grid(
    dims: &[usize],
    phis: &[f64],
    stresses: &[f64],
    particles: &[usize],
) -> Vec<(usize, f64, f64, usize)> {
    let mut out = Vec::new();
    for &d in dims {
        for &p in phis {
            for &n in particles {
                for &s in stresses {
                    out.push((d, p, s, n));
                }
            }
        }
    }
    out
}

impl Sweep {
    /// Open an existing sweep folder (reads `manifest.json`).
    pub fn open(dir: &Path) -> Result<Sweep, SweepError> {
        let path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&path).map_err(io(&path))?;
        let manifest: Manifest = serde_json::from_str(&text).map_err(|e| SweepError::Io {
            path: path.clone(),
            message: format!("not a sweep manifest: {e}"),
        })?;
        Ok(Sweep {
            dir: dir.to_path_buf(),
            manifest,
        })
    }

    /// Create the sweep folder, or extend an existing one: points already in its manifest keep
    /// their index (and folder); new states are appended. The settings must match the existing
    /// ones (a different strain or fidelity would mix incomparable runs).
    pub fn create_or_extend(
        dir: &Path,
        label: &str,
        settings: SweepSettings,
        states: &[(usize, f64, f64, usize)],
    ) -> Result<Sweep, SweepError> {
        std::fs::create_dir_all(dir.join("points")).map_err(io(dir))?;
        let mut manifest = if dir.join(MANIFEST).is_file() {
            let old = Sweep::open(dir)?.manifest;
            if old.settings != settings {
                return Err(SweepError::Manifest(format!(
                    "{} already holds a sweep with other settings ({:?}); use another --out folder, \
                     or the same settings ({:?} requested)",
                    dir.display(),
                    old.settings,
                    settings
                )));
            }
            old
        } else {
            Manifest {
                version: 1,
                label: label.to_string(),
                settings: settings.clone(),
                points: Vec::new(),
            }
        };
        for &(dim, phi, stress, particles) in states {
            let k = manifest.points.len();
            let p = StatePoint {
                index: k,
                dim,
                phi,
                stress,
                particles,
                seed: settings.seed + k as u64,
            };
            if !manifest.points.iter().any(|q| q.same_state(&p)) {
                manifest.points.push(p);
            }
        }
        let sweep = Sweep {
            dir: dir.to_path_buf(),
            manifest,
        };
        sweep.write_manifest()?;
        Ok(sweep)
    }

    fn write_manifest(&self) -> Result<(), SweepError> {
        let path = self.dir.join(MANIFEST);
        let text = serde_json::to_string_pretty(&self.manifest).unwrap_or_default();
        crate::network::write_atomic(&path, text.as_bytes()).map_err(io(&path))
    }

    /// Folder of point k.
    pub fn point_dir(&self, point: &StatePoint) -> PathBuf {
        self.dir.join("points").join(point.dir_name())
    }

    /// The simulator's run folder of a point.
    pub fn run_folder(&self, point: &StatePoint) -> suspension::folder::RunFolder {
        suspension::folder::RunFolder::new(self.point_dir(point).join(RUN_SUBDIR))
    }

    /// State of point k, read from its folder.
    pub fn status(&self, point: &StatePoint) -> PointStatus {
        let d = self.point_dir(point);
        if d.join(DONE).is_file() {
            match std::fs::read_to_string(d.join(JAMMED)) {
                Ok(m) => PointStatus::Jammed(m.trim().to_string()),
                Err(_) => PointStatus::Done,
            }
        } else if d.join(FAILED).is_file() {
            PointStatus::Failed(std::fs::read_to_string(d.join(FAILED)).unwrap_or_default())
        } else if d.join(SIM_DONE).is_file() {
            PointStatus::Simulated
        } else if d.join(RUN_SUBDIR).is_dir() {
            PointStatus::Partial
        } else {
            PointStatus::Pending
        }
    }

    /// Whether the point's network was analysed (its averages written): every done point, and
    /// a jammed one with frames past the transient.
    pub fn has_network(&self, point: &StatePoint) -> bool {
        self.point_dir(point)
            .join("network")
            .join(files::AVERAGES_JSON)
            .is_file()
    }

    /// Network options of the sweep's points.
    pub fn network_options(&self, progress: bool) -> NetworkOptions {
        NetworkOptions {
            analysis: crate::analysis::AnalysisOptions {
                triangles: self.manifest.settings.triangles,
                force_scale: self.manifest.settings.force_scale,
                ..Default::default()
            },
            transient: self.manifest.settings.transient,
            progress,
        }
    }

    /// Run (or resume, or finish) point `k`: the unit of work of a sweep and of a job-array
    /// task. A complete point is left alone. On failure the point's `failed` marker holds the
    /// message and the error is returned.
    pub fn run_point(
        &self,
        k: usize,
        sim: &dyn Simulator,
        progress: &(dyn Fn(f64) + Sync),
    ) -> Result<PointOutcome, SweepError> {
        let count = self.manifest.points.len();
        let point = self
            .manifest
            .points
            .get(k)
            .ok_or(SweepError::NoSuchPoint { index: k, count })?;
        let dir = self.point_dir(point);
        if dir.join(DONE).is_file() {
            return Ok(PointOutcome::AlreadyDone);
        }
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        // Held to the end of this call: one process per point.
        let _lock = match crate::lock::PointLock::acquire(&dir) {
            Ok(lock) => lock,
            Err(crate::lock::LockError::Held(holder)) => {
                return Err(SweepError::Busy {
                    index: k,
                    name: point.dir_name(),
                    holder,
                })
            }
            Err(crate::lock::LockError::Io(e)) => return Err(io(&dir.join(crate::lock::LOCK))(e)),
        };
        if dir.join(DONE).is_file() {
            // Finished by the lock's previous holder while this process waited for it.
            return Ok(PointOutcome::AlreadyDone);
        }
        let pj = dir.join("point.json");
        crate::network::write_atomic(
            &pj,
            serde_json::to_string_pretty(point)
                .unwrap_or_default()
                .as_bytes(),
        )
        .map_err(io(&pj))?;
        let _ = std::fs::remove_file(dir.join(FAILED));
        if !dir.join(SIM_DONE).is_file() {
            // A marker from an attempt that did not get as far as `sim.done`.
            let _ = std::fs::remove_file(dir.join(JAMMED));
        }
        let result = self.run_point_inner(point, &dir, sim, progress);
        if let Err(e) = &result {
            let _ =
                crate::network::write_atomic(&dir.join(FAILED), crate::with_causes(e).as_bytes());
        }
        result
    }

    fn run_point_inner(
        &self,
        point: &StatePoint,
        dir: &Path,
        sim: &dyn Simulator,
        progress: &(dyn Fn(f64) + Sync),
    ) -> Result<PointOutcome, SweepError> {
        let name = point.dir_name();
        let run_dir = dir.join(RUN_SUBDIR);
        let mut outcome = PointOutcome::NetworkOnly;
        if !dir.join(SIM_DONE).is_file() {
            outcome = if run_dir.is_dir() {
                PointOutcome::Resumed
            } else {
                PointOutcome::Ran
            };
            std::fs::create_dir_all(&run_dir).map_err(io(&run_dir))?;
            let ended = sim
                .run(point, &self.manifest.settings, &run_dir, progress)
                .map_err(|source| SweepError::Simulation {
                    index: point.index,
                    name: name.clone(),
                    source,
                })?;
            if let SimOutcome::Jammed { strain } = ended {
                // Before `sim.done`, so that a point with `sim.done` always says which it was.
                let m = dir.join(JAMMED);
                crate::network::write_atomic(&m, format!("jammed at strain {strain}\n").as_bytes())
                    .map_err(io(&m))?;
            }
            let m = dir.join(SIM_DONE);
            crate::network::write_atomic(&m, sim.describe(&self.manifest.settings).as_bytes())
                .map_err(io(&m))?;
        }
        // A jammed run is a result (η_r infinite); its frames past the transient, before the
        // jam, are still the network at jamming (the paper measures τ1^J there).
        let jammed = std::fs::read_to_string(dir.join(JAMMED)).ok();
        let analyse = jammed.is_none()
            || suspension::folder::RunFolder::new(&run_dir).latest_strain()
                >= self.manifest.settings.transient;
        if analyse {
            run_network(&run_dir, &dir.join("network"), &self.network_options(false)).map_err(
                |e| SweepError::Network {
                    index: point.index,
                    name: name.clone(),
                    message: e.to_string(),
                },
            )?;
        }
        let (done, outcome) = match jammed {
            Some(j) => {
                let note = if analyse {
                    "network of the frames before it"
                } else {
                    "recorded, no network"
                };
                (format!("{}: {note}\n", j.trim()), PointOutcome::Jammed)
            }
            None => ("simulation and network complete\n".to_string(), outcome),
        };
        let m = dir.join(DONE);
        crate::network::write_atomic(&m, done.as_bytes()).map_err(io(&m))?;
        Ok(outcome)
    }

    /// Run every unfinished point, `jobs` at a time, with progress bars (runs done / total and
    /// each active run's strain; drawn only on a terminal). Failed points do not stop the
    /// others; they are listed in the returned error. Writes `summary.csv` at the end.
    pub fn run_all(&self, sim: &dyn Simulator, jobs: usize) -> Result<SweepReport, SweepError> {
        let points = &self.manifest.points;
        let total = points.len();
        let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
        let overall = multi.add(ProgressBar::new(total as u64));
        overall.set_style(
            ProgressStyle::with_template(
                "runs {bar:30.cyan} {pos}/{len} done [{elapsed_precise}] {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let already = points
            .iter()
            .filter(|p| self.status(p).is_complete())
            .count();
        overall.set_position(already as u64);
        let todo: Vec<usize> = points
            .iter()
            .filter(|p| !self.status(p).is_complete())
            .map(|p| p.index)
            .collect();
        let strain = self.manifest.settings.strain;
        let mut failures = Vec::<String>::new();
        let mut busy = Vec::<usize>::new();
        let mut outcomes = Vec::<(usize, PointOutcome)>::new();
        suspension::pool::run_pool(
            jobs,
            &todo,
            |k| {
                let p = &points[k];
                let bar = multi.add(ProgressBar::new(1000));
                bar.set_style(
                    ProgressStyle::with_template("  {prefix:40} {bar:25} strain {msg}")
                        .unwrap_or_else(|_| ProgressStyle::default_bar()),
                );
                bar.set_prefix(p.dir_name());
                let cb = |g: f64| {
                    bar.set_position(((g / strain).clamp(0.0, 1.0) * 1000.0) as u64);
                    bar.set_message(format!("{g:.2}/{strain}"));
                };
                let r = self.run_point(k, sim, &cb);
                bar.finish_and_clear();
                multi.remove(&bar);
                r
            },
            |k, r| {
                match r {
                    Ok(o) => outcomes.push((k, *o)),
                    Err(e @ SweepError::Busy { .. }) => {
                        overall.println(e.to_string());
                        busy.push(k);
                    }
                    Err(e) => {
                        overall.println(format!("failed: {e}"));
                        failures.push(e.to_string());
                    }
                }
                overall.inc(1);
                true
            },
        );
        overall.finish_and_clear();
        self.write_summary()?;
        if !failures.is_empty() {
            return Err(SweepError::Failures {
                failed: failures.len(),
                total,
                messages: failures.join("\n"),
            });
        }
        outcomes.sort_by_key(|o| o.0);
        Ok(SweepReport {
            total,
            already_done: already,
            outcomes,
            busy,
        })
    }

    /// `summary.csv`: one row per complete point and convention with the averages, `outcome`
    /// `finished`; a jammed point has one row, with no convention and no averages (nothing
    /// was measured past the transient), ⟨γ̇⟩ 0, η_r `inf` and `outcome` `jammed`.
    pub fn write_summary(&self) -> Result<PathBuf, SweepError> {
        let mut s = String::from(
            "index,dim,phi,particles,stress,boundary,frames,tau0_mean,tau0_std,tau1_mean,tau1_std,\
             tau0_per_n_mean,tau0_per_n_std,tau1_per_n_mean,tau1_per_n_std,edges_mean,loops_mean,\
             winding_loops_mean,winding_loops_per_component_mean,winding_rank_mean,span_rank1_mean,span_rank1_fraction,shear_rate_mean,eta_r,\
             outcome\n",
        );
        let f = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
        for p in &self.manifest.points {
            match self.status(p) {
                PointStatus::Done => {}
                PointStatus::Jammed(_) => {
                    let _ = writeln!(
                        s,
                        // No boundary, 0 frames averaged, 15 empty statistics.
                        "{},{},{},{},{},,0{}0,inf,jammed",
                        p.index,
                        p.dim,
                        p.phi,
                        p.particles,
                        p.stress,
                        ",".repeat(16)
                    );
                    continue;
                }
                _ => continue,
            }
            let Ok(avg) =
                read_averages(&self.point_dir(p).join("network").join(files::AVERAGES_JSON))
            else {
                continue;
            };
            for c in &avg.conventions {
                let g = |m: Measure| c.stats.get(&m).copied().unwrap_or_default();
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},finished",
                    p.index,
                    p.dim,
                    p.phi,
                    p.particles,
                    p.stress,
                    crate::analysis::boundary_name(c.boundary),
                    c.frames,
                    f(g(Measure::Tau0).mean),
                    f(g(Measure::Tau0).std),
                    f(g(Measure::Tau1).mean),
                    f(g(Measure::Tau1).std),
                    f(g(Measure::Tau0PerN).mean),
                    f(g(Measure::Tau0PerN).std),
                    f(g(Measure::Tau1PerN).mean),
                    f(g(Measure::Tau1PerN).std),
                    f(g(Measure::Edges).mean),
                    f(g(Measure::Loops).mean),
                    f(g(Measure::WindingLoops).mean),
                    f(g(Measure::WindingLoopsPerComponent).mean),
                    f(g(Measure::WindingRank).mean),
                    f(g(Measure::SpanRank1).mean),
                    f(c.spanning_fraction.get(&Measure::SpanRank1).copied()),
                    f(avg.rheology.as_ref().and_then(|r| r.shear_rate.mean)),
                    f(avg.rheology.as_ref().and_then(|r| r.eta_r)),
                );
            }
        }
        let path = self.dir.join("summary.csv");
        crate::network::write_atomic(&path, s.as_bytes()).map_err(io(&path))?;
        Ok(path)
    }
}

/// A point's state as its folder shows it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PointStatus {
    /// Nothing yet.
    Pending,
    /// A simulation was started and did not finish (killed or running).
    Partial,
    /// Simulation finished, network not yet.
    Simulated,
    /// Complete.
    Done,
    /// Complete: the simulation jammed (the marker's text, e.g. `jammed at strain 0.04`).
    Jammed(String),
    /// Last attempt failed, with its message.
    Failed(String),
}

impl PointStatus {
    /// Whether nothing is left to do for the point (done, or done as jammed).
    pub fn is_complete(&self) -> bool {
        matches!(self, PointStatus::Done | PointStatus::Jammed(_))
    }
}

/// What `run_point` did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum PointOutcome {
    /// It was complete already.
    AlreadyDone,
    /// Simulated from scratch, then analysed.
    Ran,
    /// A partial simulation was resumed, then analysed.
    Resumed,
    /// Only the network step was (re)done.
    NetworkOnly,
    /// Simulated (from scratch or resumed) and found jammed: recorded, with the network of its
    /// frames before the jam where any lie past the transient.
    Jammed,
}

/// What `run_all` did.
#[derive(Clone, Debug)]
pub struct SweepReport {
    /// Points in the manifest.
    pub total: usize,
    /// Complete before this call.
    pub already_done: usize,
    /// Per point run now.
    pub outcomes: Vec<(usize, PointOutcome)>,
    /// Points left to another process that holds their lock.
    pub busy: Vec<usize>,
}
