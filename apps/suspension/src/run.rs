//! Running a simulation into a run directory, resuming it, and asking whether it is finished.

use crate::config::{Config, Control};
use crate::error::SimError;
use crate::folder::RunFolder;
use crate::frame::Frame;
use crate::frames_io;
use crate::output::{
    fnv1a, stress_controlled_viscosity, truncate_rheology, write_atomic, BlockStart, Checkpoint,
    Progress, RheologyRow,
};
use crate::sim::{Event, Guards, Simulation, Stop};
use crate::space::{Dim2, Dim3, Space};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Told the strain of every frame as it is recorded (for progress displays of callers).
pub type FrameCallback = std::sync::Arc<dyn Fn(f64) + Send + Sync>;

/// How a run is driven (beyond its configuration).
#[derive(Clone, Default)]
pub struct RunOptions {
    /// Show a progress bar on stderr (hidden anyway when stderr is not a terminal).
    pub progress: bool,
    /// Stop (as if killed) once this many steps have been taken in total: nothing more is
    /// written, not even a checkpoint. For tests and for bounded work slices.
    pub stop_after_steps: Option<u64>,
    /// Draw the bar (whatever `progress` says) as one line of this group, labelled with the
    /// state point, so that runs going on at once (`validate --jobs`) each keep a line;
    /// `None`: a bar of its own when `progress`.
    pub progress_group: Option<MultiProgress>,
    /// Guard: end this session cleanly (checkpoint, outcome [`RunOutcome::Stopped`]) after
    /// this many steps of it; overrides the configuration's `max_steps`.
    pub max_steps: Option<u64>,
    /// Guard: end this session cleanly after this many seconds of its step loop; overrides
    /// the configuration's `max_wall`.
    pub max_wall: Option<f64>,
    /// Called with the strain of each frame once its row is written.
    pub on_frame: Option<FrameCallback>,
}

impl std::fmt::Debug for RunOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("progress", &self.progress)
            .field("stop_after_steps", &self.stop_after_steps)
            .field("progress_group", &self.progress_group.is_some())
            .field("max_steps", &self.max_steps)
            .field("max_wall", &self.max_wall)
            .field("on_frame", &self.on_frame.is_some())
            .finish()
    }
}

/// How a run (or this session of it) ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RunOutcome {
    /// The end strain was reached.
    Finished,
    /// Shear-jammed before the end strain (see [`JamWatch`]): over, with η_r infinite.
    Jammed,
    /// Ended before the end strain by a guard (`max_steps`, `max_wall`) or by
    /// [`RunOptions::stop_after_steps`]; `resume` continues it.
    #[default]
    Stopped,
}

impl RunOutcome {
    /// The outcome's name in summaries and tables (`finished`, `jammed`, `stopped`).
    pub fn as_str(&self) -> &'static str {
        match self {
            RunOutcome::Finished => "finished",
            RunOutcome::Jammed => "jammed",
            RunOutcome::Stopped => "stopped",
        }
    }
}

/// Shear-jamming detection under stress control. The step loop is cut into blocks of
/// `jam_steps` steps, aligned on the step count (so a resumed run judges the blocks an
/// uninterrupted one does: the checkpoint carries the current block's start); a block over
/// which the relative viscosity `σ̃ Δt / Δγ` exceeds `jam_viscosity`, the strain advancing by
/// `Δγ ≤ σ̃ Δt / jam_viscosity` in the time `Δt` the block took (`Δγ ≤ 0` included), is
/// jammed. Both numbers are dimensionless; a viscosity is what stress control measures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JamWatch {
    steps: u64,
    viscosity: f64,
    stress: f64,
    start: Option<BlockStart>,
}

impl JamWatch {
    /// The watch `config` asks for, continuing the block that began at `start`; `None` under
    /// rate control (the strain advances at the imposed rate) or with `jam_steps = 0`.
    pub fn new(config: &Config, start: Option<BlockStart>) -> Option<JamWatch> {
        match config.control() {
            Control::Stress(stress) if config.jam_steps > 0 => Some(JamWatch {
                steps: config.jam_steps,
                viscosity: config.jam_viscosity,
                stress,
                start,
            }),
            _ => None,
        }
    }

    /// Takes the state after a step; true when it closes a whole block that was jammed.
    pub fn observe(&mut self, step: u64, time: f64, strain: f64) -> bool {
        if !step.is_multiple_of(self.steps) {
            return false;
        }
        let jammed = match self.start {
            Some(s) if s.step + self.steps == step => {
                (strain - s.strain) * self.viscosity < self.stress * (time - s.time)
            }
            _ => false,
        };
        self.start = Some(BlockStart { step, time, strain });
        jammed
    }

    /// Start of the block under way (what a checkpoint keeps).
    pub fn block_start(&self) -> Option<BlockStart> {
        self.start
    }
}

/// What a run (or the finished part of one) produced, from its rheology series.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunSummary {
    /// The run directory.
    pub dir: PathBuf,
    /// 2 or 3.
    pub dim: usize,
    /// Particles.
    pub particles: usize,
    /// Whether the end strain was reached.
    pub finished: bool,
    /// How the run (or this session of it) ended.
    pub outcome: RunOutcome,
    /// Frames (= rheology rows) on disk.
    pub frames: usize,
    /// Frames past the transient, which the averages below are over (0: the averages are
    /// NaN, nothing having been measured there).
    pub averaged_frames: usize,
    /// Steps taken in total.
    pub steps: u64,
    /// Two-stage steps rejected and retried shorter in this session (their state grew
    /// stiff within a step; `Simulation::rejected_steps`), not counted in `steps`.
    pub rejected_steps: u64,
    /// Strain reached.
    pub strain: f64,
    /// Wall time of the step loop over all sessions up to now (a session killed between
    /// checkpoints loses the time since its last one; checkpoints of format 1 recorded none).
    pub wall_seconds: f64,
    /// Time-averaged shear rate `Δγ/Δt` over the frames past the transient, `σ̃/η_r` under
    /// stress control (0 for a jammed run: its flow stopped).
    pub mean_shear_rate: f64,
    /// Time-averaged relative viscosity past the transient: under stress control
    /// [`crate::output::stress_controlled_viscosity`] of the frames, ⟨σ⟩/γ̇ under rate
    /// control; infinite for a jammed run.
    pub viscosity: f64,
    /// Mean contacts per particle past the transient.
    pub contacts_per_particle: f64,
    /// Mean fraction of contacts that are frictional past the transient.
    pub frictional_fraction: f64,
    /// Mean of the per-frame mean overlaps.
    pub mean_overlap: f64,
    /// Largest overlap in any frame.
    pub max_overlap: f64,
    /// The Coulomb bound that ran (`fn-minus-f0` or `fn`).
    pub friction_bound: String,
    /// Normal stiffness k_n that ran.
    pub kn: f64,
}

/// Where a run directory stands.
#[derive(Clone, Debug, PartialEq)]
pub enum RunStatus {
    /// No `run.toml`: not a run directory (or not started).
    Absent,
    /// Started; `strain` and `frames` of the last checkpoint (0 before the first one).
    InProgress {
        /// Strain at the last checkpoint.
        strain: f64,
        /// Frames at the last checkpoint.
        frames: u64,
    },
    /// Ended by a guard (`max_steps`, `max_wall`) at `strain` with `frames` written;
    /// `resume` continues it.
    Stopped {
        /// Strain where it stopped.
        strain: f64,
        /// Frames written.
        frames: u64,
    },
    /// The end strain was reached and every output is complete.
    Finished,
    /// Shear-jammed at `strain`, before the end strain: over (`resume` does not continue it).
    Jammed {
        /// Strain where it jammed.
        strain: f64,
    },
}

/// Runs `config` into `out_dir` (created; must not already hold a run) and returns the summary.
pub fn run(config: &Config, out_dir: &Path, progress: bool) -> Result<RunSummary, SimError> {
    run_with(
        config,
        out_dir,
        &RunOptions {
            progress,
            ..Default::default()
        },
    )
}

/// [`run`] with explicit options. Everything that can refuse the configuration (its keys,
/// memory, the box, the initial packing) is checked before anything is written, so a refused
/// run leaves no `run.toml` behind to block a rerun.
pub fn run_with(
    config: &Config,
    out_dir: &Path,
    opts: &RunOptions,
) -> Result<RunSummary, SimError> {
    config.validate()?;
    if RunFolder::new(out_dir).is_started() {
        return Err(SimError::RunDir {
            path: out_dir.display().to_string(),
            message: "already holds a run (run.toml exists): use `suspension resume` or another \
                      directory"
                .into(),
        });
    }
    let resolved = config.resolved();
    let text = resolved.to_run_toml()?;
    let hash = fnv1a(text.as_bytes());
    match config.dim {
        2 => {
            let sim = Simulation::<Dim2>::new(&resolved)?;
            start_fresh(sim, out_dir, Some(&text), hash, opts)
        }
        _ => {
            let sim = Simulation::<Dim3>::new(&resolved)?;
            start_fresh(sim, out_dir, Some(&text), hash, opts)
        }
    }
}

/// Starts `sim` (a fresh simulation) in `dir`: writes `run_toml` first when given (a new run),
/// else keeps the `run.toml` there (a run killed before its first checkpoint); `hash` is that
/// file's.
fn start_fresh<S: Space>(
    sim: Simulation<S>,
    dir: &Path,
    run_toml: Option<&str>,
    hash: u64,
    opts: &RunOptions,
) -> Result<RunSummary, SimError> {
    let folder = RunFolder::new(dir);
    if let Some(text) = run_toml {
        fs::create_dir_all(dir).map_err(|e| SimError::io(dir, e))?;
        write_atomic(&folder.run_toml(), text.as_bytes())?;
    }
    frames_io::remove_chunks_from(&folder.frames_dir(), 0)
        .map_err(|e| SimError::Frames(e.to_string()))?;
    write_atomic(&folder.rheology_csv(), RheologyRow::header().as_bytes())?;
    let _ = fs::remove_file(folder.checkpoint());
    let session = Session {
        hash,
        frames: 0,
        chunks: 0,
        wall_before: 0.0,
        block_start: Some(BlockStart::ORIGIN),
    };
    drive(sim, dir, session, opts)
}

pub(crate) fn read_run_toml(dir: &Path) -> Result<(Config, u64), SimError> {
    let path = RunFolder::new(dir).run_toml();
    if !path.exists() {
        return Err(SimError::RunDir {
            path: dir.display().to_string(),
            message: "no run.toml: not a suspension run directory".into(),
        });
    }
    let text = fs::read_to_string(&path).map_err(|e| SimError::io(&path, e))?;
    let config = Config::from_run_toml(&text).map_err(|e| match e {
        SimError::Toml { message, .. } => SimError::Toml {
            path: path.display().to_string(),
            message,
        },
        other => other,
    })?;
    config.validate()?;
    Ok((config, fnv1a(text.as_bytes())))
}

/// Continues the run in `dir` from its last checkpoint (see [`resume_with`]).
pub fn resume(dir: &Path, progress: bool) -> Result<RunSummary, SimError> {
    resume_with(
        dir,
        &RunOptions {
            progress,
            ..Default::default()
        },
    )
}

/// Continues a killed run: frames and rheology rows written after the last checkpoint are
/// dropped, and the run goes on from there, giving the same outputs as an uninterrupted run.
/// A run killed before its first checkpoint starts again from its seed; a finished run is
/// left alone. A corrupt checkpoint, or a missing one where chunks show it existed, is an
/// error.
pub fn resume_with(dir: &Path, opts: &RunOptions) -> Result<RunSummary, SimError> {
    let (config, hash) = read_run_toml(dir)?;
    let frames_dir = RunFolder::new(dir).frames_dir();
    match config.dim {
        2 => resume_dim::<Dim2>(&config, dir, &frames_dir, hash, opts),
        _ => resume_dim::<Dim3>(&config, dir, &frames_dir, hash, opts),
    }
}

fn resume_dim<S: Space>(
    config: &Config,
    dir: &Path,
    frames_dir: &Path,
    hash: u64,
    opts: &RunOptions,
) -> Result<RunSummary, SimError> {
    let ckpt_path = RunFolder::new(dir).checkpoint();
    let Some(ck) = Checkpoint::<S>::load(dir)? else {
        let chunks =
            frames_io::list_chunks(frames_dir).map_err(|e| SimError::Frames(e.to_string()))?;
        if chunks.len() > 1 {
            return Err(SimError::Checkpoint {
                path: ckpt_path.display().to_string(),
                message: format!(
                    "missing, but {} frame chunks exist: it was written and then removed; the \
                     run cannot be continued (start it again in a new directory)",
                    chunks.len()
                ),
            });
        }
        return start_fresh(Simulation::<S>::new(config)?, dir, None, hash, opts);
    };
    if ck.config_hash != hash {
        return Err(SimError::Checkpoint {
            path: ckpt_path.display().to_string(),
            message: "run.toml changed since the checkpoint was written".into(),
        });
    }
    if ck.radii.len() != config.particles {
        return Err(SimError::Checkpoint {
            path: ckpt_path.display().to_string(),
            message: format!(
                "holds {} particles, run.toml says {}",
                ck.radii.len(),
                config.particles
            ),
        });
    }
    // The box was made from run.toml's φ and the radii: a checkpoint whose box does not give
    // that φ back is not this run's (or was damaged where the checksum cannot tell).
    let volume: f64 = ck.box_lengths[..S::DIM].iter().product();
    let phi = ck.radii.iter().map(|&a| S::measure(a)).sum::<f64>() / volume;
    let same = (phi - config.phi).abs() <= 1e-9 * config.phi; // false for NaN too
    if !same {
        return Err(SimError::Checkpoint {
            path: ckpt_path.display().to_string(),
            message: format!(
                "its radii fill its box {:?} to φ = {phi}, run.toml says φ = {}",
                &ck.box_lengths[..S::DIM],
                config.phi
            ),
        });
    }
    frames_io::remove_chunks_from(frames_dir, ck.chunks as usize)
        .map_err(|e| SimError::Frames(e.to_string()))?;
    truncate_rheology(&RunFolder::new(dir).rheology_csv(), ck.frames as usize)?;
    match ck.progress {
        Progress::Finished => {
            return summarize(
                config,
                dir,
                RunOutcome::Finished,
                ck.step,
                ck.strain,
                ck.wall_seconds,
            )
        }
        Progress::Jammed => {
            return summarize(
                config,
                dir,
                RunOutcome::Jammed,
                ck.step,
                ck.strain,
                ck.wall_seconds,
            )
        }
        Progress::Running | Progress::Stopped => {}
    }
    let session = Session {
        hash,
        frames: ck.frames,
        chunks: ck.chunks,
        wall_before: ck.wall_seconds,
        block_start: ck.block_start,
    };
    let sim = from_checkpoint(config, ck)?;
    drive(sim, dir, session, opts)
}

/// The simulation a checkpoint holds, bit for bit (solver guesses and spring step included).
fn from_checkpoint<S: Space>(
    config: &Config,
    ck: Checkpoint<S>,
) -> Result<Simulation<S>, SimError> {
    let box0 = match S::DIM {
        2 => graph_persistence::PeriodicBox::new_2d(ck.box_lengths[0], ck.box_lengths[1])?,
        _ => graph_persistence::PeriodicBox::new_3d(
            ck.box_lengths[0],
            ck.box_lengths[1],
            ck.box_lengths[2],
        )?,
    };
    let mut sim = Simulation::<S>::from_parts(
        config,
        ck.radii,
        ck.positions,
        Some(ck.orientations),
        box0,
        ck.strain,
        ck.time,
        ck.step,
        ck.memory,
    )?;
    sim.set_guesses(ck.q0, ck.q1);
    sim.set_spring_dt(ck.spring_dt);
    Ok(sim)
}

/// The force and torque balance of the state a run's last checkpoint holds (for a finished
/// or jammed run, its last frame): the state is evaluated again from the checkpoint (one
/// velocity solve, as a resumed run's first) and measured by
/// [`Simulation::balance_residual_per_particle`]. `None` without a checkpoint.
pub fn checkpoint_balance(dir: &Path) -> Result<Option<f64>, SimError> {
    let (config, _) = read_run_toml(dir)?;
    match config.dim {
        2 => checkpoint_balance_dim::<Dim2>(&config, dir),
        _ => checkpoint_balance_dim::<Dim3>(&config, dir),
    }
}

fn checkpoint_balance_dim<S: Space>(config: &Config, dir: &Path) -> Result<Option<f64>, SimError> {
    let Some(ck) = Checkpoint::<S>::load(dir)? else {
        return Ok(None);
    };
    let mut sim = from_checkpoint(config, ck)?;
    sim.compute()?;
    Ok(Some(sim.balance_residual_per_particle()))
}

/// Where the run in `dir` stands (reads `run.toml` and the checkpoint only).
pub fn run_status(dir: &Path) -> Result<RunStatus, SimError> {
    if !RunFolder::new(dir).is_started() {
        return Ok(RunStatus::Absent);
    }
    let (config, _) = read_run_toml(dir)?;
    let found = match config.dim {
        2 => Checkpoint::<Dim2>::load(dir)?.map(|c| (c.progress, c.strain, c.frames)),
        _ => Checkpoint::<Dim3>::load(dir)?.map(|c| (c.progress, c.strain, c.frames)),
    };
    Ok(match found {
        Some((Progress::Finished, _, _)) => RunStatus::Finished,
        Some((Progress::Jammed, strain, _)) => RunStatus::Jammed { strain },
        Some((Progress::Stopped, strain, frames)) => RunStatus::Stopped { strain, frames },
        Some((Progress::Running, strain, frames)) => RunStatus::InProgress { strain, frames },
        None => RunStatus::InProgress {
            strain: 0.0,
            frames: 0,
        },
    })
}

/// Whether `dir` holds a finished run (false for anything unreadable).
pub fn is_finished(dir: &Path) -> bool {
    matches!(run_status(dir), Ok(RunStatus::Finished))
}

/// [`RunFolder::is_over`] of `dir`.
pub fn is_over(dir: &Path) -> bool {
    RunFolder::new(dir).is_over()
}

/// What the step loop of a session starts from besides the simulation: the `run.toml` hash,
/// frames and chunks on disk, earlier sessions' wall time, the jamming watch's block.
struct Session {
    hash: u64,
    frames: u64,
    chunks: u64,
    wall_before: f64,
    block_start: Option<BlockStart>,
}

#[allow(clippy::too_many_arguments)]
fn checkpoint<S: Space>(
    sim: &Simulation<S>,
    dir: &Path,
    hash: u64,
    frames: u64,
    chunks: u64,
    progress: Progress,
    wall_seconds: f64,
    block_start: Option<BlockStart>,
) -> Result<(), SimError> {
    Checkpoint::<S> {
        config_hash: hash,
        progress,
        step: sim.steps(),
        time: sim.time(),
        strain: sim.strain(),
        frames,
        chunks,
        box_lengths: sim.unsheared_box().lengths(),
        radii: sim.radii().to_vec(),
        positions: sim.positions().to_vec(),
        orientations: sim.orientations().to_vec(),
        memory: sim.memory().to_vec(),
        q0: sim.state().q0.clone(),
        q1: sim.state().q1.clone(),
        spring_dt: sim.spring_dt(),
        wall_seconds,
        block_start,
    }
    .save(dir)
}

fn row<S: Space>(sim: &Simulation<S>, dt: f64) -> RheologyRow {
    let st = sim.state();
    let s = st.stress;
    // Particle pressure: solvent has no trace, so the total's trace is the particles'.
    let pressure = -(0..S::DIM).map(|k| s[(k, k)]).sum::<f64>() / S::DIM as f64;
    RheologyRow {
        strain: sim.strain(),
        shear_rate: st.rate,
        stress: s[(0, 1)],
        viscosity: s[(0, 1)] / st.rate,
        n1: s[(0, 0)] - s[(1, 1)],
        n2: s[(1, 1)] - s[(2, 2)],
        pressure,
        contacts: st.contacts.len(),
        frictional_contacts: st.frictional(),
        max_overlap: st.max_overlap(),
        dt,
        mean_overlap: st.mean_overlap(),
        time: sim.time(),
    }
}

pub(crate) fn frames_err(e: frames_io::FramesError) -> SimError {
    SimError::Frames(e.to_string())
}

fn progress_bar(opts: &RunOptions, config: &Config, strain: f64) -> ProgressBar {
    if !opts.progress && opts.progress_group.is_none() {
        return ProgressBar::hidden();
    }
    let total = (config.strain * 1000.0).ceil() as u64;
    let (pb, label) = match &opts.progress_group {
        Some(group) => {
            let label = format!(
                "{}D N={} φ={} {} ",
                config.dim,
                config.particles,
                config.phi,
                match (config.stress, config.rate) {
                    (Some(s), _) => format!("σ̃={s}"),
                    (None, Some(r)) => format!("γ̇={r}"),
                    (None, None) => String::new(),
                }
            );
            (group.add(ProgressBar::new(total)), label)
        }
        None => (
            ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr()),
            String::new(),
        ),
    };
    let style = ProgressStyle::with_template(&format!(
        "{label}{{bar:30}} strain {{prefix}} {{msg}} [{{elapsed_precise}} elapsed, {{eta}} left]"
    ))
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    pb.set_style(style);
    pb.set_position((strain * 1000.0) as u64);
    pb
}

/// Clears a finished run's bar, and frees its line in a group.
fn done_with(pb: &ProgressBar, opts: &RunOptions) {
    pb.finish_and_clear();
    if let Some(group) = &opts.progress_group {
        group.remove(pb);
    }
}

/// The step loop ([`Simulation::advance_to`]): rows and frames when due, chunks at chunk
/// boundaries and a checkpoint after the step that follows each; the run ends where it
/// jams or a guard says so.
fn drive<S: Space>(
    mut sim: Simulation<S>,
    dir: &Path,
    session: Session,
    opts: &RunOptions,
) -> Result<RunSummary, SimError> {
    let Session {
        hash,
        mut frames,
        mut chunks,
        wall_before,
        block_start,
    } = session;
    let started = Instant::now();
    let wall = || wall_before + started.elapsed().as_secs_f64();
    let config = sim.config().clone();
    let mut guards = Guards {
        jam: JamWatch::new(&config, block_start),
        max_steps: opts.max_steps.or(config.max_steps),
        max_wall: opts.max_wall.or(config.max_wall),
        halt_at_step: opts.stop_after_steps,
    };
    let folder = RunFolder::new(dir);
    let (frames_dir, rheo_path) = (folder.frames_dir(), folder.rheology_csv());
    let mut rheo = std::io::BufWriter::new(
        fs::OpenOptions::new()
            .append(true)
            .open(&rheo_path)
            .map_err(|e| SimError::io(&rheo_path, e))?,
    );
    let chunk = config.frames_per_chunk as u64;
    let every = config.frame_every;
    let mut buffer: Vec<Frame> = Vec::with_capacity(chunk as usize);
    let pb = progress_bar(opts, &config, sim.strain());
    let mut last_viscosity = f64::NAN;
    // Writes the buffered frames as the next chunk (its first frame is the one after those
    // already in chunks: a run ended by a guard leaves a short chunk) and syncs the rows.
    let flush = |buffer: &mut Vec<Frame>,
                 rheo: &mut std::io::BufWriter<fs::File>,
                 frames: u64,
                 chunks: &mut u64|
     -> Result<(), SimError> {
        if !buffer.is_empty() {
            let first = frames as usize - buffer.len();
            frames_io::write_chunk_at(&frames_dir, *chunks as usize, first, buffer)
                .map_err(frames_err)?;
            buffer.clear();
            *chunks += 1;
        }
        rheo.flush().map_err(|e| SimError::io(&rheo_path, e))?;
        rheo.get_ref()
            .sync_data()
            .map_err(|e| SimError::io(&rheo_path, e))
    };
    // A chunk was just written: checkpoint after the next step.
    let mut boundary = false;
    let schedule = (frames..).map(|k| k as f64 * every);
    let stop = sim.advance_to(config.strain, schedule, &mut guards, |sim, event| {
        match event {
            Event::Computed => {}
            Event::Frame => {
                let r = row(sim, sim.choose_dt());
                last_viscosity = r.viscosity;
                rheo.write_all(r.to_line().as_bytes())
                    .map_err(|e| SimError::io(&rheo_path, e))?;
                buffer.push(sim.frame());
                frames += 1;
                if let Some(tell) = &opts.on_frame {
                    tell(sim.strain());
                }
                if buffer.len() as u64 == chunk {
                    boundary = true;
                    flush(&mut buffer, &mut rheo, frames, &mut chunks)?;
                }
            }
            Event::Stepped { jam_block } => {
                if boundary {
                    // After the step: the state is the start of the next step, and the
                    // solver's guesses are this step's (last stage's) solutions, exactly as
                    // the uninterrupted run has them.
                    let w = wall();
                    let progress = Progress::Running;
                    checkpoint(sim, dir, hash, frames, chunks, progress, w, jam_block)?;
                    sim.restart_solver();
                    boundary = false;
                }
                if sim.steps().is_multiple_of(50) {
                    pb.set_position((sim.strain().max(0.0) * 1000.0) as u64);
                    pb.set_prefix(format!("{:.3}", sim.strain()));
                    pb.set_message(format!(
                        "γ̇ {:.3e} η_r {:.3}",
                        sim.state().rate,
                        last_viscosity
                    ));
                }
            }
        }
        Ok::<(), SimError>(())
    })?;
    let (progress, outcome) = match stop {
        Stop::End => (Progress::Finished, RunOutcome::Finished),
        Stop::Jammed => (Progress::Jammed, RunOutcome::Jammed),
        Stop::Guard => (Progress::Stopped, RunOutcome::Stopped),
        Stop::Halted => {
            // As if killed: nothing more is written.
            rheo.flush().map_err(|e| SimError::io(&rheo_path, e))?;
            done_with(&pb, opts);
            let (steps, strain) = (sim.steps(), sim.strain());
            let s = summarize(&config, dir, RunOutcome::Stopped, steps, strain, wall())?;
            return Ok(RunSummary {
                rejected_steps: sim.rejected_steps(),
                ..s
            });
        }
    };
    flush(&mut buffer, &mut rheo, frames, &mut chunks)?;
    let final_wall = wall();
    let jam_block = guards.jam.and_then(|w| w.block_start());
    checkpoint(
        &sim, dir, hash, frames, chunks, progress, final_wall, jam_block,
    )?;
    drop(rheo);
    done_with(&pb, opts);
    if outcome != RunOutcome::Stopped && config.format == crate::config::FrameFormat::Lfdem {
        write_lfdem(dir)?;
    }
    let s = summarize(&config, dir, outcome, sim.steps(), sim.strain(), final_wall)?;
    Ok(RunSummary {
        rejected_steps: sim.rejected_steps(),
        ..s
    })
}

/// `format = "lfdem"`: the finished run's frames also as LF_DEM text files,
/// `DIR/lfdem/par_run.dat` and `int_run.dat`, written into a temporary folder and renamed, so
/// a folder under the final name is always complete.
fn write_lfdem(dir: &Path) -> Result<(), SimError> {
    let folder = RunFolder::new(dir);
    let frames = frames_io::read_run(&folder.frames_dir()).map_err(frames_err)?;
    let tmp = dir.join(format!("{LFDEM_SUBDIR}.tmp"));
    let done = folder.lfdem_dir();
    let lfdem_err = |e: &dyn std::fmt::Display| SimError::Frames(format!("LF_DEM output: {e}"));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|e| lfdem_err(&e))?;
    }
    crate::lfdem::write_frames(&tmp, "run", &frames).map_err(|e| lfdem_err(&e))?;
    if done.exists() {
        std::fs::remove_dir_all(&done).map_err(|e| lfdem_err(&e))?;
    }
    std::fs::rename(&tmp, &done).map_err(|e| lfdem_err(&e))
}

/// Folder of the LF_DEM text copy of a run's frames (`format = "lfdem"`).
pub const LFDEM_SUBDIR: &str = "lfdem";

fn summarize(
    config: &Config,
    dir: &Path,
    outcome: RunOutcome,
    steps: u64,
    strain: f64,
    wall_seconds: f64,
) -> Result<RunSummary, SimError> {
    let rows = RunFolder::new(dir).rheology()?;
    // Only frames past the transient: with none there, the averages are NaN, not the
    // transient's (frame 0 is the unsheared packing).
    let late: Vec<&RheologyRow> = rows
        .iter()
        .filter(|r| r.strain >= config.transient)
        .collect();
    let mean = |f: &dyn Fn(&RheologyRow) -> f64| {
        if late.is_empty() {
            f64::NAN
        } else {
            late.iter().map(|r| f(r)).sum::<f64>() / late.len() as f64
        }
    };
    let (mean_rate, viscosity) = if outcome == RunOutcome::Jammed {
        // The flow stopped: its steady state has γ̇ = 0, whatever the frames before it had.
        (0.0, f64::INFINITY)
    } else {
        match config.control() {
            Control::Stress(s) => {
                let viscosity = stress_controlled_viscosity(s, late.iter().map(|r| r.shear_rate));
                // The time-averaged rate Δγ/Δt, so that η_r = σ̃/rate as on a flow curve.
                (s / viscosity, viscosity)
            }
            Control::Rate(g) => (mean(&|r| r.shear_rate), mean(&|r| r.stress) / g),
        }
    };
    Ok(RunSummary {
        dir: dir.to_path_buf(),
        dim: config.dim,
        particles: config.particles,
        finished: outcome == RunOutcome::Finished,
        outcome,
        frames: rows.len(),
        averaged_frames: late.len(),
        steps,
        rejected_steps: 0,
        strain,
        wall_seconds,
        mean_shear_rate: mean_rate,
        viscosity,
        contacts_per_particle: mean(&|r| 2.0 * r.contacts as f64 / config.particles as f64),
        frictional_fraction: mean(&|r| {
            if r.contacts == 0 {
                0.0
            } else {
                r.frictional_contacts as f64 / r.contacts as f64
            }
        }),
        mean_overlap: mean(&|r| r.mean_overlap),
        max_overlap: rows.iter().map(|r| r.max_overlap).fold(0.0, f64::max),
        friction_bound: config.friction_bound.as_str().to_string(),
        kn: config.kn_value(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The watch of a fresh run (its first block starts at step 0).
    fn watch(stress: f64) -> JamWatch {
        let config = Config {
            stress: Some(stress),
            jam_steps: 10,
            jam_viscosity: 1e6,
            ..Config::default()
        };
        JamWatch::new(&config, Some(BlockStart::ORIGIN)).expect("stress control watches")
    }

    /// Feeds `steps` steps of constant `dt` and strain increment `dg` after `from`; returns
    /// the steps at which the watch said jammed.
    fn feed(w: &mut JamWatch, from: (u64, f64, f64), steps: u64, dt: f64, dg: f64) -> Vec<u64> {
        let (step, time, strain) = from;
        (1..=steps)
            .filter(|k| w.observe(step + k, time + *k as f64 * dt, strain + *k as f64 * dg))
            .map(|k| step + k)
            .collect()
    }

    #[test]
    fn a_flowing_block_is_not_jammed_and_a_stalled_or_backward_one_is() {
        // η = σ̃ Δt / Δγ: 10 · 1e-3 / 1e-5 = 1e3, flowing.
        let mut w = watch(10.0);
        assert!(feed(&mut w, (0, 0.0, 0.0), 40, 1e-3, 1e-5).is_empty());
        // 10 · 1.0 / 1e-6 = 1e7 > 1e6: the first whole block of it is jammed.
        let mut w = watch(10.0);
        assert_eq!(feed(&mut w, (0, 0.0, 0.0), 20, 1.0, 1e-6), vec![10, 20]);
        // Just below the bound (η = 5e5) is still flow.
        let mut w = watch(10.0);
        assert!(feed(&mut w, (0, 0.0, 0.0), 20, 1.0, 2e-5).is_empty());
        // No progress, or backward creep, is jammed whatever the time.
        for dg in [0.0, -1e-3] {
            let mut w = watch(10.0);
            assert_eq!(feed(&mut w, (0, 0.0, 0.0), 10, 1e-9, dg), vec![10]);
        }
    }

    #[test]
    fn only_whole_blocks_are_judged() {
        // Started mid-block (a resume from a checkpoint without a block start): the partial
        // block 15..20 is not judged, the next whole one is.
        let config = Config {
            stress: Some(10.0),
            jam_steps: 10,
            ..Config::default()
        };
        let mut w = JamWatch::new(&config, None).unwrap();
        assert_eq!(feed(&mut w, (15, 0.0, 0.0), 15, 1.0, 0.0), vec![30]);
        // A start that is not this block's (another block's) is not judged either.
        let mut w = watch(10.0);
        assert!(feed(&mut w, (10, 0.0, 0.0), 10, 1.0, 0.0).is_empty());
        // A block start carried over (a checkpoint with one) is judged as if never stopped.
        let start = BlockStart {
            step: 10,
            time: 0.0,
            strain: 0.0,
        };
        let mut w = JamWatch::new(&config, Some(start)).unwrap();
        assert_eq!(feed(&mut w, (15, 5.0, 0.0), 5, 1.0, 0.0), vec![20]);
        assert_eq!(
            w.block_start(),
            Some(BlockStart {
                step: 20,
                time: 10.0,
                strain: 0.0
            })
        );
    }

    #[test]
    fn rate_control_and_jam_steps_zero_have_no_watch() {
        let rate = Config {
            rate: Some(1.0),
            ..Config::default()
        };
        assert!(JamWatch::new(&rate, None).is_none());
        let off = Config {
            stress: Some(1.0),
            jam_steps: 0,
            ..Config::default()
        };
        assert!(JamWatch::new(&off, None).is_none());
    }
}
