//! Run configuration: every key of a scene TOML file, its defaults (the paper's), validation,
//! and the resolved form written to `DIR/run.toml`.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::Path;

use crate::error::SimError;
use crate::sparse_hydro::SolverMethod;

/// Hydrodynamic model ("model only what a scene requires"; apps/suspension/docs/model.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Fidelity {
    /// One-body Stokes drag (plus the contact dashpots); no pair hydrodynamics.
    Drag,
    /// Drag + squeeze lubrication `X^A` of the pairs within `xi_max`.
    Normal,
    /// Drag + `X^A, Y^A, Y^B, Y^C` of the pairs within `xi_max` (the reference simulations).
    Full,
}

impl Fidelity {
    /// Name as written in configs.
    pub fn as_str(&self) -> &'static str {
        match self {
            Fidelity::Drag => "drag",
            Fidelity::Normal => "normal",
            Fidelity::Full => "full",
        }
    }
}

impl std::fmt::Display for Fidelity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Time integration of the positions, the strain and the contact springs.
///
/// `Integrator::default()` is Euler: what a record written before the integrator was a
/// setting ran (a `run.toml` or a sweep manifest without the key). A new [`Config`] defaults
/// to [`DEFAULT_INTEGRATOR`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Explicit Euler, first order: one velocity solve per step.
    #[default]
    Euler,
    /// Heun's predictor–corrector (explicit trapezoidal rule), second order: velocities at the
    /// start of the step and at its Euler-predicted end, averaged; two solves per step.
    Heun,
    /// The midpoint predictor–corrector, second order: velocities at the start of the step
    /// predict the midpoint, whose velocities take the whole step; two solves per step.
    Midpoint,
}

impl Integrator {
    /// Name as written in configs.
    pub fn as_str(&self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::Heun => "heun",
            Integrator::Midpoint => "midpoint",
        }
    }
}

impl std::fmt::Display for Integrator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Which Coulomb bound limits the tangential spring force.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FrictionBound {
    /// `|f_t| ≤ μ (f_n − F0)`: the reference code that produced the paper's data (default).
    #[serde(rename = "fn-minus-f0")]
    FnMinusF0,
    /// `|f_t| ≤ μ f_n`: the bound as the paper's text states it.
    #[serde(rename = "fn")]
    Fn,
}

impl FrictionBound {
    /// Name as written in configs and outputs.
    pub fn as_str(&self) -> &'static str {
        match self {
            FrictionBound::FnMinusF0 => "fn-minus-f0",
            FrictionBound::Fn => "fn",
        }
    }
}

/// Frame output format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrameFormat {
    /// Columnar chunk files only (through `frames_io`).
    Columnar,
    /// Columnar chunks and, at the end of the run, LF_DEM `par_*`/`int_*` text frames too.
    Lfdem,
}

/// How the normal stiffness is chosen when `kn` is not given as a number.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum KnRule {
    /// `kn_per_stress` × the stress scale (the model's default).
    #[default]
    Stress,
    /// `kn = "auto"`: the default times [`KN_AUTO_FACTOR`] of the dimension, the factor that
    /// holds the overlap targets (largest overlap ≤ [`OVERLAP_TARGET_MAX`] a, mean ≤
    /// [`OVERLAP_TARGET_MEAN`] a) where the default missed them most.
    Auto,
}

impl KnRule {
    fn is_default(&self) -> bool {
        *self == KnRule::Stress
    }
}

/// The largest overlap the model aims at, in radii.
pub const OVERLAP_TARGET_MAX: f64 = 0.05;
/// The mean overlap the model aims at, in radii.
pub const OVERLAP_TARGET_MEAN: f64 = 0.01;

/// `kn = "auto"`: the factor on the default stiffness, 2D and 3D. Overlaps scale as force
/// over stiffness, and under stress control the forces are set by σ̃, so the factor is the
/// worst miss of the default: the largest overlap over the 4-strain flow-curve grid
/// (apps/suspension/docs/validate-full), 0.072 a in 2D and 0.106 a in 3D, over the 0.05 a
/// target, rounded up (the mean overlaps, at most 0.0099 a and 0.0136 a, ask for less). The
/// extremes table (apps/suspension/docs/validate-extremes) measures what it does.
pub const KN_AUTO_FACTOR: [f64; 2] = [1.5, 2.2];

/// How the shear is driven.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Control {
    /// Imposed shear stress σ̃ (σ0 units); γ̇ solved every step.
    Stress(f64),
    /// Imposed shear rate γ̇ (γ̇0 units).
    Rate(f64),
}

/// A simulation's configuration. Every field is a TOML key; missing keys take the defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// Dimension, 2 (monolayer) or 3.
    pub dim: usize,
    /// Number of particles N.
    pub particles: usize,
    /// Area (2D) or volume (3D) fraction.
    pub phi: f64,
    /// Imposed stress σ̃ (stress control). Exactly one of `stress` and `rate`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stress: Option<f64>,
    /// Imposed shear rate γ̇ (rate control).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate: Option<f64>,
    /// Strain at which the run stops.
    pub strain: f64,
    /// Strain between frames (and rheology rows).
    pub frame_every: f64,
    /// Seed of the initial configuration.
    pub seed: u64,
    /// Hydrodynamic model (`drag`, `normal`, `full`; default `full`, the model of the
    /// reference simulations).
    pub fidelity: Fidelity,
    /// Pairs with reduced gap `ξ = 2h/(a_i+a_j)` below this lubricate (`normal`/`full`).
    pub xi_max: f64,
    /// Linear solver of the `normal`/`full` levels: `auto` (default: `cholesky` in 2D,
    /// `sparsified` in 3D up to 3000 particles, `pcg` above), `cholesky` (sparse, one
    /// factorisation per step), `sparsified` (conjugate gradients preconditioned by the
    /// factor of the strong couplings), `lagged` (a factor reused as conjugate-gradient
    /// preconditioner while it pays) or `pcg` (block-Jacobi conjugate gradients). The drag level always uses its
    /// diagonal-preconditioned CG.
    pub solver: SolverMethod,
    /// Where the conjugate-gradient solves (`sparsified`, `lagged`, `pcg`) stop: the residual
    /// `|b − R x|` at most this fraction of `|b|` (default [`DEFAULT_CG_TOLERANCE`]).
    /// `cholesky` solves exactly and ignores it.
    pub cg_tolerance: f64,
    /// Where the conjugate-gradient solves of a midpoint step's first stage stop, at states
    /// that are not frames (default [`DEFAULT_PREDICTOR_CG_TOLERANCE`]). That stage's
    /// velocities only place the second stage, whose velocities make the step, so their
    /// error enters the step at second order; frames are always solved to `cg_tolerance`.
    /// It applies where `cg_tolerance` does; other integrators ignore it.
    pub predictor_cg_tolerance: f64,
    /// Frame output format.
    pub format: FrameFormat,
    /// Friction coefficient μ.
    pub mu: f64,
    /// Coulomb bound variant.
    pub friction_bound: FrictionBound,
    /// Normal stiffness k_n (F0/a² units; spring force k_n ā δ). Unset: `kn_per_stress` times
    /// the stress scale (σ̃, or max(1, 10 γ̇) under rate control). The resolved value is written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kn: Option<f64>,
    /// k_n per unit stress scale when `kn` is unset (default 1000/(6π)).
    pub kn_per_stress: f64,
    /// How k_n is chosen when `kn` is unset: `stress` (default) or `auto` (scene files say
    /// `kn = "auto"`, the command line `--kn auto`; see [`KnRule::Auto`]). `run.toml` writes
    /// the rule and the k_n it chose.
    #[serde(skip_serializing_if = "KnRule::is_default")]
    pub kn_rule: KnRule,
    /// k_t / k_n (default 1/2).
    pub kt_ratio: f64,
    /// Contact relaxation time t_r: normal dashpot `4 k_n t_r`; negative: frozen lubrication
    /// `X^A(ξ=0)`; zero: no normal dashpot.
    pub relaxation_time: f64,
    /// Whether the contact dashpot has its tangential part (coefficient `Y^A` at contact).
    pub tangential_dashpot: bool,
    /// Solve for the rotations even where nothing can turn a particle (μ = 0 at `normal`),
    /// which the simulator otherwise leaves out: the results are the same, only slower. For
    /// measuring what leaving them out saves.
    pub solve_all_dofs: bool,
    /// Adds each sphere's own stresslet in the imposed strain, `(20/3)π η0 a³ E∞` (Einstein:
    /// η_r → 1 + 2.5φ in the dilute limit). Off by default: the reference simulator LF_DEM
    /// leaves it out (its stress is contacts + pair stresslets + solvent, apps/suspension/docs/model.md), and
    /// with it on η_r sits 2.5φ (3D) or (10/3) Σπa³/A (2D, 3.1 at φ_A = 0.78) above LF_DEM's on
    /// the same configuration (tests/lfdem_model.rs).
    pub one_body_stresslet: bool,
    /// Lubrication regularisation δ (reduced gap), also sets the contact dashpot values.
    pub delta: f64,
    /// Largest non-affine displacement per step (a units). Set directly, or through
    /// `tolerance`; give one of the two. Unset, [`Config::default_disp_max`] chooses it (the
    /// midpoint step as accurate as the reference simulator's scheme, by stress); the resolved
    /// value is written to `run.toml`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub disp_max: Option<f64>,
    /// Accuracy asked for: the largest relative error of the time-averaged η_r against the
    /// converged (step → 0) answer, for example `0.003`. [`Config::set_tolerance`] (and a
    /// scene file's `tolerance` key) sets the integrator and `disp_max` from it by
    /// [`scheme_for_tolerance`] (implicit springs only; the measurements are in
    /// apps/suspension/docs/tolerance and docs/scheme-pairs). `run.toml` records all three.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// Stability cap of the explicit spring integration: `dt ≤ dt_stability / λ`, with λ the
    /// largest contact relaxation rate `k ā / (dashpot + reduced drag)`.
    pub dt_stability: f64,
    /// Contact springs integrated implicitly (linearised backward Euler): each spring acts in
    /// the velocity solve as an extra dashpot `k ā Δt`, so its force is the one at the end of
    /// the step and the stability bound `dt_stability` no longer limits the step (only
    /// `disp_max` does). Default on: as accurate as the reference simulator's explicit
    /// springs at 2–4× fewer steps (measured; apps/suspension/docs/implicit-springs).
    pub implicit_springs: bool,
    /// Time integrator: `midpoint` (default, with [`Config::default_disp_max`]) or `heun`,
    /// second order with two velocity solves per step (with `implicit_springs` the springs
    /// follow the trapezoidal rule, apps/suspension/docs/model.md, time stepping); or `euler`,
    /// first order with one solve per step (whose error model a `tolerance` uses).
    pub integrator: Integrator,
    /// Verlet skin (a units).
    pub skin: f64,
    /// Frames per chunk file; a checkpoint is written at every chunk boundary.
    pub frames_per_chunk: usize,
    /// Strain dropped as transient when the run summary averages.
    pub transient: f64,
    /// Shear-jamming detection (stress control only): the step loop is cut into blocks of
    /// this many steps, and a run whose relative viscosity over a whole block,
    /// `σ̃ Δt / Δγ`, exceeds `jam_viscosity` (or whose strain did not advance over it) ends
    /// as jammed. Under stress control a jammed state never reaches its end strain, so
    /// without this the run would step forever. 0 turns the detection off.
    pub jam_steps: u64,
    /// The relative viscosity over a block of `jam_steps` steps above which the run counts as
    /// jammed (default 10⁶: flowing runs stay below 10⁴, jammed ones pass 10⁹ within a few
    /// steps; apps/suspension/README.md).
    pub jam_viscosity: f64,
    /// Guard: end this session cleanly (checkpoint written, outcome `stopped`, resumable)
    /// once it has taken this many steps. A limit on one session's work, not part of the
    /// run: not written to `run.toml` (`suspension resume --max-steps` sets it again).
    #[serde(skip_serializing)]
    pub max_steps: Option<u64>,
    /// Guard: end this session cleanly once its step loop has run this many wall-clock
    /// seconds (as `max_steps`; not written to `run.toml`).
    #[serde(skip_serializing)]
    pub max_wall: Option<f64>,
}

/// The default integrator: second order, with the step of [`LFDEM_ACCURACY_STEPS`]. Euler at
/// 10⁻³, the default before, errs by +0.2–0.5 % in the thickened state.
pub const DEFAULT_INTEGRATOR: Integrator = Integrator::Midpoint;
/// The step bound where no stress-dependent default applies (rate control, explicit springs,
/// an integrator other than midpoint), and the midpoint step a `tolerance` runs: within 0.1 %
/// of the converged η_r in 2D (σ̃ = 10) and 3D (σ̃ = 1 and 10)
/// (apps/suspension/docs/scheme-pairs).
pub const DEFAULT_DISP_MAX: f64 = 3e-3;
/// The midpoint step as accurate as the reference simulator's own scheme (explicit springs,
/// Euler, `disp_max` 10⁻³), as `(σ̃, disp_max)` by dimension: at each listed stress, the
/// largest step of a doubling series (1.5·10⁻³ … 2.4·10⁻²) whose paired η_r error against
/// midpoint at 7.5·10⁻⁴ is no larger than that scheme's (`scheme_pairs midpoint-steps`,
/// apps/suspension/docs/scheme-pairs): the upper end of its error's one-standard-error
/// interval, |mean| + s.e. over the windows, is within that scheme's. Between two listed
/// stresses [`lfdem_accuracy_step`] takes the step of the higher (the error grows with the
/// stress), below the first the first's, above the last no more than [`DEFAULT_DISP_MAX`].
pub const LFDEM_ACCURACY_STEPS: [&[(f64, f64)]; 2] = [
    &[(0.1, 1.2e-2), (1.0, 1.2e-2), (10.0, 6e-3), (50.0, 3e-3)],
    &[(1.0, 1.2e-2), (10.0, 3e-3)],
];

/// The step of [`LFDEM_ACCURACY_STEPS`] at `stress` in dimension `dim`.
pub fn lfdem_accuracy_step(dim: usize, stress: f64) -> f64 {
    let table = LFDEM_ACCURACY_STEPS[usize::from(dim != 2)];
    match table.iter().find(|&&(s, _)| stress <= s) {
        Some(&(_, step)) => step,
        // Beyond the measured stresses the error grows on: no step longer than the default
        // that ran there before.
        None => table[table.len() - 1].1.min(DEFAULT_DISP_MAX),
    }
}
/// The conjugate-gradient stopping rule, the relative residual at which the solves stop.
/// Paired windows from the same states (3D N = 500, φ = 0.56, σ̃ = 1, 10, 100;
/// apps/suspension/docs/scheme-pairs) move η_r by at most 10⁻⁵ % against 10⁻¹² at σ̃ ≤ 10 and
/// 3·10⁻³ % at 100, far below the step's own error, for 1.5–1.6× less time per strain.
pub const DEFAULT_CG_TOLERANCE: f64 = 1e-6;
/// The stopping rule of runs made before [`Config::cg_tolerance`] was a key.
pub const LEGACY_CG_TOLERANCE: f64 = 1e-12;
/// The first stage's stopping rule (see [`Config::predictor_cg_tolerance`]). Paired windows
/// (3D N = 500, φ = 0.56, σ̃ = 1, 10, 100; apps/suspension/docs/scheme-pairs) move η_r by
/// 0.003–0.05 %, within 1.6 standard errors of zero and below the step's own error, for
/// 11–21 % less time; at 10⁻² a bias appears at σ̃ = 1.
pub const DEFAULT_PREDICTOR_CG_TOLERANCE: f64 = 1e-3;

/// The step bound of the reference simulator's scheme (explicit springs, Euler), the default
/// with Euler before [`DEFAULT_INTEGRATOR`] was second order.
pub const EULER_DISP_MAX: f64 = 1e-3;

impl Default for Config {
    fn default() -> Self {
        Config {
            dim: 2,
            particles: 500,
            phi: 0.78,
            stress: None,
            rate: None,
            strain: 20.0,
            frame_every: 0.01,
            seed: 1,
            fidelity: Fidelity::Full,
            xi_max: 0.5,
            solver: SolverMethod::Auto,
            cg_tolerance: DEFAULT_CG_TOLERANCE,
            predictor_cg_tolerance: DEFAULT_PREDICTOR_CG_TOLERANCE,
            format: FrameFormat::Columnar,
            mu: 1.0,
            friction_bound: FrictionBound::FnMinusF0,
            kn: None,
            kn_per_stress: 1000.0 / (6.0 * PI),
            kn_rule: KnRule::Stress,
            kt_ratio: 0.5,
            relaxation_time: 1e-3,
            tangential_dashpot: true,
            solve_all_dofs: false,
            one_body_stresslet: false,
            delta: 1e-3,
            disp_max: None,
            tolerance: None,
            dt_stability: 0.5,
            implicit_springs: true,
            integrator: DEFAULT_INTEGRATOR,
            skin: 1.0,
            frames_per_chunk: 50,
            transient: 1.0,
            jam_steps: 1000,
            jam_viscosity: 1e6,
            max_steps: None,
            max_wall: None,
        }
    }
}

/// The implicit scheme's relative error in the time-averaged η_r per unit `disp_max` at σ̃ = 1,
/// in 2D and in 3D. The scheme is first order, so the error grows in proportion to the step;
/// it also grows with the stress, as σ̃^[`ETA_ERROR_STRESS_EXPONENT`]. Fitted to paired windows
/// against the converged explicit scheme at σ̃ = 1 and 10 in each dimension
/// (apps/suspension/docs/tolerance).
pub const ETA_ERROR_PER_DISP_MAX: [f64; 2] = [0.41, 0.8];

/// How the error per unit step grows with the stress: at the same `disp_max`, σ̃ = 10 has
/// about 6 times the error of σ̃ = 1, in 2D and in 3D alike.
pub const ETA_ERROR_STRESS_EXPONENT: f64 = 0.8;

/// The largest step bound a tolerance may set (2D, 3D): the largest at which the error was
/// measured at σ̃ = 1. At low stress the model would allow larger steps than any measured.
pub const TOLERANCE_DISP_MAX_CAP: [f64; 2] = [8.7e-3, 2.5e-2];

/// The tolerances offered: below the smallest the step would be far below what has been
/// measured; above the largest the first-order model has not been checked.
pub const TOLERANCE_RANGE: (f64, f64) = (1e-4, 2e-2);

/// The step bound `disp_max` expected to deliver a relative η_r error of `tolerance` in
/// dimension `dim` at the imposed stress `stress` ([`ETA_ERROR_PER_DISP_MAX`] times
/// σ̃^[`ETA_ERROR_STRESS_EXPONENT`]), at most [`TOLERANCE_DISP_MAX_CAP`].
pub fn disp_max_for_tolerance(dim: usize, stress: f64, tolerance: f64) -> f64 {
    let k = usize::from(dim != 2);
    let per_step = ETA_ERROR_PER_DISP_MAX[k] * stress.powf(ETA_ERROR_STRESS_EXPONENT);
    (tolerance / per_step).min(TOLERANCE_DISP_MAX_CAP[k])
}

/// The largest relative η_r error measured for the midpoint step at [`DEFAULT_DISP_MAX`]:
/// paired windows against the converged explicit scheme gave +0.01 % ± 0.11 % (2D φ_A = 0.78,
/// σ̃ = 10), −0.02 % ± 0.01 % (3D φ = 0.56, σ̃ = 1) and −0.03 % ± 0.07 % (3D σ̃ = 10)
/// (apps/suspension/docs/scheme-pairs). A tolerance at least this large may run it.
pub const MIDPOINT_TOLERANCE: f64 = 1e-3;

/// The highest stress at which the midpoint step's error was measured: above it (the
/// thickened network limits the step whatever the order: at 10⁻² its error was already
/// several per cent at 3D σ̃ = 10) a tolerance runs Euler by its model.
pub const MIDPOINT_TOLERANCE_MAX_STRESS: f64 = 10.0;

/// The scheme and step bound that deliver a relative η_r error of at most `tolerance` at the
/// imposed stress, for the cheaper number of velocity solves per strain (about `1/disp_max`
/// for Euler, `2/disp_max` for midpoint): the midpoint step at [`DEFAULT_DISP_MAX`] where its
/// measured error ([`MIDPOINT_TOLERANCE`], up to [`MIDPOINT_TOLERANCE_MAX_STRESS`]) meets the
/// tolerance and Euler's model would need more solves, Euler by
/// [`disp_max_for_tolerance`] otherwise. `named` is the integrator the user named: Euler is
/// then taken as asked; midpoint only where its error is measured to meet the tolerance;
/// Heun's error was not modelled, so it is refused.
pub fn scheme_for_tolerance(
    dim: usize,
    stress: f64,
    tolerance: f64,
    named: Option<Integrator>,
) -> Result<(Integrator, f64), String> {
    let euler = disp_max_for_tolerance(dim, stress, tolerance);
    let midpoint_meets = tolerance >= MIDPOINT_TOLERANCE && stress <= MIDPOINT_TOLERANCE_MAX_STRESS;
    match named {
        Some(Integrator::Euler) => Ok((Integrator::Euler, euler)),
        Some(Integrator::Midpoint) if midpoint_meets => {
            Ok((Integrator::Midpoint, DEFAULT_DISP_MAX))
        }
        Some(Integrator::Midpoint) => Err(format!(
            "{tolerance} at σ̃ = {stress} is beyond what the midpoint step's error is measured to \
             meet (a tolerance ≥ {MIDPOINT_TOLERANCE} at σ̃ ≤ {MIDPOINT_TOLERANCE_MAX_STRESS}): \
             drop the integrator (Euler's model then sets the step), or give disp_max"
        )),
        Some(other) => Err(format!(
            "is calibrated for the euler and midpoint integrators, but the integrator named is \
             {other}: give disp_max with {other}, or drop the integrator"
        )),
        None if midpoint_meets && 2.0 / DEFAULT_DISP_MAX < 1.0 / euler => {
            Ok((Integrator::Midpoint, DEFAULT_DISP_MAX))
        }
        None => Ok((Integrator::Euler, euler)),
    }
}

/// Largest φ for which the initial configuration is guaranteed (2D, 3D).
pub const PHI_MAX_2D: f64 = 0.84;
/// Largest φ in 3D.
pub const PHI_MAX_3D: f64 = 0.62;

/// A lower bound on the memory per particle, in bytes: measured peak resident sizes are
/// 1.7 kB (2D, `drag`, N = 8000), 2.3 kB (3D, `drag`, N = 2000) and 15 kB (2D, `full`,
/// N = 2000) per particle, so a particle count refused on this bound could not have run.
pub const BYTES_PER_PARTICLE: f64 = 1000.0;

/// The bound on memory where the machine's is unknown (1 TiB).
pub const MEMORY_FALLBACK: f64 = 1024.0 * 1024.0 * 1024.0 * 1024.0;

/// This machine's physical memory in bytes (`MemTotal` of `/proc/meminfo`), or
/// [`MEMORY_FALLBACK`] where that cannot be read.
pub fn machine_memory() -> f64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            let line = t.lines().find(|l| l.starts_with("MemTotal:"))?;
            let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kib * 1024.0)
        })
        .filter(|b| b.is_finite() && *b > 0.0)
        .unwrap_or(MEMORY_FALLBACK)
}

fn bad(key: &str, msg: impl Into<String>) -> SimError {
    SimError::Config {
        key: key.to_string(),
        message: msg.into(),
    }
}

fn positive(key: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(
            key,
            format!("must be a positive finite number, got {v}"),
        ))
    }
}

impl Config {
    /// Reads a scene TOML file (unknown keys are errors).
    pub fn from_toml_file(path: &Path) -> Result<Config, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::io(path, e))?;
        Config::from_toml_str(&text).map_err(|e| match e {
            SimError::Toml { message, .. } => SimError::Toml {
                path: path.display().to_string(),
                message,
            },
            other => other,
        })
    }

    /// Parses a TOML text; a `version` key (as written in `run.toml`) is ignored.
    pub fn from_toml_str(text: &str) -> Result<Config, SimError> {
        let table = Self::table(text)?;
        if table.contains_key("tolerance") && table.contains_key("disp_max") {
            return Err(bad(
                "tolerance",
                "give either tolerance (the accuracy wanted) or disp_max (the step bound), not \
                 both",
            ));
        }
        let named = Self::named_integrator(&table)?;
        let mut config = Self::from_table(table)?;
        if let Some(t) = config.tolerance {
            config.set_tolerance(t, named)?;
        }
        Ok(config)
    }

    /// The integrator a scene file names (`None` where it names none).
    pub fn integrator_named_in(path: &Path) -> Result<Option<Integrator>, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::io(path, e))?;
        Self::named_integrator(&Self::table(&text)?)
    }

    fn named_integrator(table: &toml::Table) -> Result<Option<Integrator>, SimError> {
        table
            .get("integrator")
            .map(|v| {
                Integrator::deserialize(v.clone()).map_err(|e| bad("integrator", e.to_string()))
            })
            .transpose()
    }

    /// Asks for a relative η_r error of at most `tolerance`: sets the integrator and
    /// `disp_max` by [`scheme_for_tolerance`] for this dimension and stress (set `dim` and
    /// `stress` first; under rate control, where the stress is not known beforehand,
    /// `validate` refuses a tolerance). `named` is the integrator the user named, if any; a
    /// refused request changes nothing.
    pub fn set_tolerance(
        &mut self,
        tolerance: f64,
        named: Option<Integrator>,
    ) -> Result<(), SimError> {
        if let Some(stress) = self.stress {
            let (integrator, disp_max) = scheme_for_tolerance(self.dim, stress, tolerance, named)
                .map_err(|m| bad("tolerance", m))?;
            self.integrator = integrator;
            self.disp_max = Some(disp_max);
        }
        self.tolerance = Some(tolerance);
        Ok(())
    }

    /// Parses a `run.toml`, which lists every key: a key missing there was not yet a key when
    /// the run started, so it takes the value that run had, not today's default
    /// (`implicit_springs`: false, the explicit springs of earlier versions;
    /// `one_body_stresslet`: true, which earlier versions always added; `integrator`:
    /// `euler`, the only one there was; `cg_tolerance`: [`LEGACY_CG_TOLERANCE`];
    /// `predictor_cg_tolerance`: the run's `cg_tolerance`, every stage solved alike).
    pub fn from_run_toml(text: &str) -> Result<Config, SimError> {
        let mut table = Self::table(text)?;
        let cg = table
            .entry("cg_tolerance")
            .or_insert(toml::Value::Float(LEGACY_CG_TOLERANCE))
            .clone();
        table.entry("predictor_cg_tolerance").or_insert(cg);
        table
            .entry("integrator")
            .or_insert(toml::Value::String(Integrator::Euler.as_str().into()));
        table
            .entry("implicit_springs")
            .or_insert(toml::Value::Boolean(false));
        table
            .entry("one_body_stresslet")
            .or_insert(toml::Value::Boolean(true));
        Self::from_table(table)
    }

    fn table(text: &str) -> Result<toml::Table, SimError> {
        text.parse().map_err(|e: toml::de::Error| SimError::Toml {
            path: String::new(),
            message: e.to_string(),
        })
    }

    fn from_table(mut table: toml::Table) -> Result<Config, SimError> {
        table.remove("version");
        // `kn = "auto"` is the rule, not a stiffness.
        if let Some(toml::Value::String(rule)) = table.get("kn") {
            if rule != "auto" {
                return Err(bad(
                    "kn",
                    format!("must be a positive number or \"auto\", got \"{rule}\""),
                ));
            }
            table.remove("kn");
            table.insert("kn_rule".into(), toml::Value::String("auto".into()));
        }
        toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| SimError::Toml {
                path: String::new(),
                message: e.to_string(),
            })
    }

    /// The driving protocol (after validation exactly one is set).
    pub fn control(&self) -> Control {
        match (self.stress, self.rate) {
            (Some(s), _) => Control::Stress(s),
            (None, Some(r)) => Control::Rate(r),
            (None, None) => Control::Stress(f64::NAN),
        }
    }

    /// The stress scale that sets k_n when it is not given.
    pub fn stress_scale(&self) -> f64 {
        match self.control() {
            Control::Stress(s) => s,
            Control::Rate(r) => (10.0 * r).max(1.0),
        }
    }

    /// The normal stiffness that runs.
    pub fn kn_value(&self) -> f64 {
        self.kn.unwrap_or_else(|| self.kn_of_rule())
    }

    /// The normal stiffness `kn_rule` chooses (what runs when `kn` is unset).
    pub fn kn_of_rule(&self) -> f64 {
        let factor = match self.kn_rule {
            KnRule::Stress => 1.0,
            KnRule::Auto => KN_AUTO_FACTOR[usize::from(self.dim == 3)],
        };
        factor * self.kn_per_stress * self.stress_scale()
    }

    /// Checks every key; the error names the key and what would be right.
    pub fn validate(&self) -> Result<(), SimError> {
        if self.dim != 2 && self.dim != 3 {
            return Err(bad("dim", format!("must be 2 or 3, got {}", self.dim)));
        }
        if self.particles < 2 {
            return Err(bad(
                "particles",
                format!("need at least 2, got {}", self.particles),
            ));
        }
        let phi_max = if self.dim == 2 {
            PHI_MAX_2D
        } else {
            PHI_MAX_3D
        };
        if !(self.phi.is_finite() && self.phi > 0.0 && self.phi <= phi_max) {
            return Err(bad(
                "phi",
                format!(
                    "must be in (0, {phi_max}] in {}D (initial configurations are built up to \
                     there), got {}",
                    self.dim, self.phi
                ),
            ));
        }
        match (self.stress, self.rate) {
            (Some(_), Some(_)) => {
                return Err(bad("stress", "give either stress or rate, not both"));
            }
            (None, None) => {
                return Err(bad(
                    "stress",
                    "give the imposed stress (--stress S) or the shear rate (--rate R)",
                ))
            }
            (Some(s), None) => positive("stress", s)?,
            (None, Some(r)) => positive("rate", r)?,
        }
        positive("strain", self.strain)?;
        positive("frame_every", self.frame_every)?;
        if !(self.xi_max.is_finite() && self.xi_max > 0.0 && self.xi_max <= 2.0) {
            return Err(bad(
                "xi_max",
                format!(
                    "must be in (0, 2] (the leading-order lubrication terms are near-field \
                     only), got {}",
                    self.xi_max
                ),
            ));
        }
        for (key, residual) in [
            ("cg_tolerance", self.cg_tolerance),
            ("predictor_cg_tolerance", self.predictor_cg_tolerance),
        ] {
            if !(residual > 0.0 && residual < 1.0) {
                return Err(bad(
                    key,
                    format!("must be in (0, 1) (a relative residual), got {residual}"),
                ));
            }
        }
        if !(self.mu.is_finite() && self.mu >= 0.0) {
            return Err(bad("mu", format!("must be ≥ 0, got {}", self.mu)));
        }
        if let Some(k) = self.kn {
            positive("kn", k)?;
            // A resolved `run.toml` has both; anything else asks for two stiffnesses.
            let rule = self.kn_of_rule();
            if self.kn_rule == KnRule::Auto && (k - rule).abs() > 1e-9 * rule {
                return Err(bad(
                    "kn",
                    format!(
                        "{k} is given with kn_rule = \"auto\", which chooses {rule}: give \
                         either a stiffness or the rule, not both"
                    ),
                ));
            }
        }
        positive("kn_per_stress", self.kn_per_stress)?;
        if !(self.kt_ratio.is_finite() && self.kt_ratio >= 0.0) {
            return Err(bad(
                "kt_ratio",
                format!("must be ≥ 0, got {}", self.kt_ratio),
            ));
        }
        if !self.relaxation_time.is_finite() {
            return Err(bad("relaxation_time", "must be finite"));
        }
        positive("delta", self.delta)?;
        if let Some(t) = self.tolerance {
            let (lo, hi) = TOLERANCE_RANGE;
            if !(t.is_finite() && (lo..=hi).contains(&t)) {
                return Err(bad(
                    "tolerance",
                    format!("must be in [{lo}, {hi}] (a relative error of η_r), got {t}"),
                ));
            }
            let Some(stress) = self.stress else {
                return Err(bad(
                    "tolerance",
                    "is calibrated under stress control (the error grows with the stress); \
                     under rate control give disp_max",
                ));
            };
            if !self.implicit_springs {
                return Err(bad(
                    "tolerance",
                    "is calibrated for the implicit springs; with the explicit springs give \
                     disp_max (and dt_stability) instead",
                ));
            }
            let (_, derived) = scheme_for_tolerance(self.dim, stress, t, Some(self.integrator))
                .map_err(|m| bad("tolerance", m))?;
            let disp_max = self.disp_max_value();
            if (disp_max - derived).abs() > 1e-9 * derived {
                return Err(bad(
                    "tolerance",
                    format!(
                        "{t} asks for disp_max {derived:e} with {} in {}D, but disp_max is {:e}: \
                         set it with Config::set_tolerance (or, resuming, it was recorded by a \
                         version with another error model: resume with that version)",
                        self.integrator, self.dim, disp_max
                    ),
                ));
            }
        }
        positive("disp_max", self.disp_max_value())?;
        positive("dt_stability", self.dt_stability)?;
        positive("skin", self.skin)?;
        if self.frames_per_chunk == 0 {
            return Err(bad("frames_per_chunk", "must be at least 1"));
        }
        if !(self.transient.is_finite() && self.transient >= 0.0) {
            return Err(bad("transient", "must be ≥ 0"));
        }
        positive("jam_viscosity", self.jam_viscosity)?;
        if self.max_steps == Some(0) {
            return Err(bad("max_steps", "must be at least 1"));
        }
        if let Some(w) = self.max_wall {
            positive("max_wall", w)?;
        }
        self.check_memory(machine_memory())
    }

    /// A lower bound on the memory a run of this configuration needs, in bytes:
    /// [`BYTES_PER_PARTICLE`] per particle.
    pub fn memory_lower_bound(&self) -> f64 {
        self.particles as f64 * BYTES_PER_PARTICLE
    }

    /// Refuses a particle count the checkpoint cannot index (32-bit contact indices) or whose
    /// memory lower bound exceeds `available` bytes (the machine's, [`machine_memory`]), so
    /// that an impossible run is refused with a message instead of aborting in an allocation.
    pub fn check_memory(&self, available: f64) -> Result<(), SimError> {
        let need = self.memory_lower_bound();
        if need > available {
            return Err(bad(
                "particles",
                format!(
                    "{} particles need at least {:.3e} bytes ({BYTES_PER_PARTICLE} per particle), \
                     more than this machine's {:.3e}",
                    self.particles, need, available
                ),
            ));
        }
        if self.particles > u32::MAX as usize {
            return Err(bad(
                "particles",
                format!(
                    "{} is more than the {} that contact indices (32 bits) can address",
                    self.particles,
                    u32::MAX
                ),
            ));
        }
        Ok(())
    }

    /// The resolved configuration (k_n and disp_max filled in) as written to `run.toml`, with
    /// the version.
    pub fn resolved(&self) -> Config {
        let mut c = self.clone();
        c.kn = Some(self.kn_value());
        c.disp_max = Some(self.disp_max_value());
        c
    }

    /// The step bound that runs.
    pub fn disp_max_value(&self) -> f64 {
        self.disp_max.unwrap_or_else(|| self.default_disp_max())
    }

    /// The step bound when `disp_max` is unset: under stress control with the implicit springs
    /// and the midpoint integrator, the step as accurate as the reference simulator's scheme
    /// at this stress ([`lfdem_accuracy_step`]); otherwise [`DEFAULT_DISP_MAX`].
    pub fn default_disp_max(&self) -> f64 {
        match self.stress {
            Some(s) if self.implicit_springs && self.integrator == Integrator::Midpoint => {
                lfdem_accuracy_step(self.dim, s)
            }
            _ => DEFAULT_DISP_MAX,
        }
    }

    /// TOML text of `run.toml`: program version, then every key.
    pub fn to_run_toml(&self) -> Result<String, SimError> {
        let body = toml::to_string(self).map_err(|e| SimError::Toml {
            path: "run.toml".into(),
            message: e.to_string(),
        })?;
        Ok(format!(
            "# Resolved configuration of a suspension run; `suspension resume DIR` reads it.\n\
             version = \"{}\"\n{body}",
            env!("CARGO_PKG_VERSION")
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tolerance_sets_the_step_by_the_error_model_of_its_dimension() {
        for (dim, per_step) in [
            (2, ETA_ERROR_PER_DISP_MAX[0]),
            (3, ETA_ERROR_PER_DISP_MAX[1]),
        ] {
            let mut c = Config {
                dim,
                phi: 0.5,
                stress: Some(1.0),
                ..Config::default()
            };
            c.set_tolerance(per_step * 2e-3, Some(Integrator::Euler))
                .unwrap();
            c.validate().unwrap();
            assert!((c.disp_max_value() - 2e-3).abs() < 1e-15, "{dim}D");
            let text = format!(
                "dim = {dim}\nphi = 0.5\nstress = 1\ntolerance = {}\n",
                per_step * 2e-3
            );
            assert_eq!(
                Config::from_toml_str(&text).unwrap(),
                c,
                "{dim}D scene file"
            );
        }
    }

    #[test]
    fn a_tolerance_takes_smaller_steps_at_higher_stress_and_never_beyond_the_measured_cap() {
        for dim in [2, 3] {
            let step = |stress: f64| {
                let mut c = Config {
                    dim,
                    phi: 0.5,
                    stress: Some(stress),
                    ..Config::default()
                };
                c.set_tolerance(1e-3, Some(Integrator::Euler)).unwrap();
                c.validate().unwrap();
                c.disp_max_value()
            };
            let ratio = step(1.0) / step(10.0);
            let want = 10f64.powf(ETA_ERROR_STRESS_EXPONENT);
            assert!((ratio - want).abs() < 1e-9 * want, "{dim}D: {ratio}");
            assert_eq!(step(1e-6), TOLERANCE_DISP_MAX_CAP[usize::from(dim == 3)]);
        }
        let mut rate_controlled = Config {
            stress: None,
            rate: Some(0.1),
            ..Config::default()
        };
        rate_controlled.set_tolerance(1e-3, None).unwrap();
        let e = rate_controlled.validate().unwrap_err().to_string();
        assert!(e.contains("tolerance") && e.contains("rate control"), "{e}");
    }

    #[test]
    fn tolerance_and_disp_max_together_are_refused_with_the_key_named() {
        let e = Config::from_toml_str("stress = 1\ntolerance = 0.003\ndisp_max = 0.001\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("tolerance") && e.contains("not both"), "{e}");
    }

    #[test]
    fn tolerances_outside_the_calibrated_range_or_with_explicit_springs_are_refused() {
        let base = Config {
            stress: Some(1.0),
            ..Config::default()
        };
        for t in [0.0, -1e-3, 5e-5, 0.1, f64::NAN] {
            let mut c = base.clone();
            c.set_tolerance(t, None).unwrap();
            let e = c.validate().unwrap_err().to_string();
            assert!(e.contains("tolerance"), "{t}: {e}");
        }
        let mut explicit = Config {
            implicit_springs: false,
            ..base.clone()
        };
        explicit.set_tolerance(3e-3, None).unwrap();
        let e = explicit.validate().unwrap_err().to_string();
        assert!(e.contains("implicit springs"), "{e}");
        // A tolerance whose step was not derived from it (set as a bare field) is caught.
        let bare = Config {
            tolerance: Some(3e-3),
            integrator: Integrator::Euler,
            ..base
        };
        let e = bare.validate().unwrap_err().to_string();
        assert!(e.contains("set_tolerance"), "{e}");
    }

    #[test]
    fn run_toml_records_the_tolerance_and_the_step_it_set() {
        let mut c = Config {
            stress: Some(1.0),
            ..Config::default()
        };
        c.set_tolerance(3e-3, Some(Integrator::Euler)).unwrap();
        let c = c.resolved();
        let text = c.to_run_toml().unwrap();
        assert!(text.contains("tolerance = 0.003"), "{text}");
        let back = Config::from_run_toml(&text).unwrap();
        assert_eq!(back, c);
        back.validate().unwrap();
        // A step recorded by another error model is not silently replaced on resume.
        let edited = text.replace(
            &format!("disp_max = {}", c.disp_max_value()),
            "disp_max = 0.0007",
        );
        assert_ne!(edited, text);
        let e = Config::from_run_toml(&edited)
            .unwrap()
            .validate()
            .unwrap_err();
        assert!(e.to_string().contains("another error model"), "{e}");
    }

    #[test]
    fn toml_round_trip_keeps_every_value() {
        let c = Config {
            stress: Some(10.0),
            kn: Some(1.0 / 3.0),
            ..Config::default()
        };
        let text = c.to_run_toml().unwrap();
        let back = Config::from_toml_str(&text).unwrap();
        assert_eq!(c, back);
        for springs in [false, true] {
            let c = Config {
                implicit_springs: springs,
                ..c.clone()
            };
            assert_eq!(Config::from_run_toml(&c.to_run_toml().unwrap()).unwrap(), c);
        }
    }

    /// The `run.toml` of `c` as a version before `key` existed wrote it.
    fn run_toml_without(c: &Config, key: &str) -> String {
        c.to_run_toml()
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with(key))
            .map(|l| format!("{l}\n"))
            .collect()
    }

    #[test]
    fn a_run_toml_from_before_implicit_springs_resumes_explicit() {
        let c = Config {
            stress: Some(1.0),
            ..Config::default()
        };
        assert!(c.implicit_springs, "the default");
        let old = run_toml_without(&c, "implicit_springs");
        assert!(!Config::from_run_toml(&old).unwrap().implicit_springs);
        // A scene file without the key takes the default.
        assert!(Config::from_toml_str(&old).unwrap().implicit_springs);
    }

    #[test]
    fn the_integrator_is_written_and_a_run_toml_from_before_it_resumes_with_euler() {
        let c = Config {
            stress: Some(1.0),
            integrator: Integrator::Heun,
            ..Config::default()
        };
        let text = c.to_run_toml().unwrap();
        assert!(text.contains("integrator = \"heun\""), "{text}");
        assert_eq!(Config::from_run_toml(&text).unwrap(), c);
        let old = run_toml_without(&c, "integrator");
        assert_eq!(
            Config::from_run_toml(&old).unwrap().integrator,
            Integrator::Euler
        );
        let scene = Config::from_toml_str("stress = 1\nintegrator = \"midpoint\"\n").unwrap();
        assert_eq!(scene.integrator, Integrator::Midpoint);
        assert!(Config::from_toml_str("stress = 1\nintegrator = \"rk4\"\n").is_err());
    }

    #[test]
    fn the_default_step_is_the_measured_one_of_the_next_listed_stress_and_is_recorded() {
        for dim in [2, 3] {
            let table = LFDEM_ACCURACY_STEPS[dim - 2];
            let at = |stress: f64| Config {
                dim,
                phi: 0.5,
                stress: Some(stress),
                ..Config::default()
            };
            for w in table.windows(2) {
                assert!(w[0].0 < w[1].0 && w[0].1 >= w[1].1, "{dim}D: {w:?}");
                let between = (w[0].0 * w[1].0).sqrt();
                assert_eq!(at(between).disp_max_value(), w[1].1, "{dim}D at {between}");
            }
            for &(s, d) in table {
                assert_eq!(at(s).disp_max_value(), d, "{dim}D at σ̃ = {s}");
            }
            assert_eq!(at(table[0].0 / 100.0).disp_max_value(), table[0].1);
            let last = table[table.len() - 1];
            assert_eq!(
                at(last.0 * 100.0).disp_max_value(),
                last.1.min(DEFAULT_DISP_MAX)
            );

            // What runs is what run.toml records, so a resumed run keeps its step.
            let c = at(table[0].0).resolved();
            assert_eq!(c.disp_max, Some(table[0].1));
            let back = Config::from_run_toml(&c.to_run_toml().unwrap()).unwrap();
            assert_eq!(back.disp_max, Some(table[0].1));
            // A step given is kept; the other schemes keep the fixed default.
            let given = Config {
                disp_max: Some(1e-3),
                ..at(0.1)
            };
            assert_eq!(given.disp_max_value(), 1e-3);
            for other in [
                Config {
                    integrator: Integrator::Euler,
                    ..at(0.1)
                },
                Config {
                    implicit_springs: false,
                    ..at(0.1)
                },
                Config {
                    stress: None,
                    rate: Some(1.0),
                    ..at(0.1)
                },
            ] {
                assert_eq!(other.disp_max_value(), DEFAULT_DISP_MAX);
            }
        }
    }

    #[test]
    fn the_default_is_the_midpoint_step_and_a_tolerance_takes_the_cheaper_measured_scheme() {
        let scene = Config::from_toml_str("stress = 10\n").unwrap();
        assert_eq!(
            (scene.integrator, scene.disp_max_value()),
            (Integrator::Midpoint, lfdem_accuracy_step(2, 10.0))
        );
        let chosen = |text: &str| {
            let c = Config::from_toml_str(text).unwrap();
            c.validate().unwrap();
            (c.integrator, c.disp_max_value())
        };
        // 1 % at 2D σ̃ = 10: Euler's model allows 3.9·10⁻³, fewer solves than midpoint's two
        // per 3·10⁻³.
        let loose = chosen("stress = 10\ntolerance = 0.01\n");
        assert_eq!(loose.0, Integrator::Euler);
        assert!((loose.1 - disp_max_for_tolerance(2, 10.0, 0.01)).abs() < 1e-15);
        // 0.2 % at 3D σ̃ = 10: Euler would need 4·10⁻⁴; midpoint's measured error meets it.
        assert_eq!(
            chosen("dim = 3\nphi = 0.5\nstress = 10\ntolerance = 0.002\n"),
            (Integrator::Midpoint, DEFAULT_DISP_MAX)
        );
        // Beyond the stresses midpoint was measured at, and below its measured error: Euler.
        let high = chosen("dim = 3\nphi = 0.5\nstress = 50\ntolerance = 0.002\n");
        assert_eq!(high.0, Integrator::Euler);
        let tight = chosen("dim = 3\nphi = 0.5\nstress = 10\ntolerance = 0.0005\n");
        assert_eq!(tight.0, Integrator::Euler);
        // Named, an integrator is kept where it can deliver, and refused where it cannot.
        let named = chosen("stress = 10\ntolerance = 0.01\nintegrator = \"midpoint\"\n");
        assert_eq!(named, (Integrator::Midpoint, DEFAULT_DISP_MAX));
        let euler =
            chosen("dim = 3\nphi = 0.5\nstress = 10\ntolerance = 0.002\nintegrator = \"euler\"\n");
        assert_eq!(euler.0, Integrator::Euler);
        let beyond = "stress = 10\ntolerance = 0.0005\nintegrator = \"midpoint\"\n";
        let e = Config::from_toml_str(beyond).unwrap_err().to_string();
        assert!(e.contains("midpoint step's error is measured"), "{e}");
    }

    #[test]
    fn a_tolerance_is_refused_with_heun_and_checked_against_the_integrator() {
        let mut c = Config {
            stress: Some(1.0),
            ..Config::default()
        };
        let e = c.set_tolerance(3e-3, Some(Integrator::Heun)).unwrap_err();
        assert!(e.to_string().contains("heun"), "{e}");
        assert_eq!(c.tolerance, None, "a refused tolerance changes nothing");
        // Set (Euler, by the cheaper step), then the integrator changed behind its back:
        // validate catches it.
        c.set_tolerance(3e-3, None).unwrap();
        assert_eq!(c.integrator, Integrator::Euler);
        c.integrator = Integrator::Midpoint;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("tolerance") && e.contains("midpoint"), "{e}");
    }

    #[test]
    fn a_run_toml_from_before_the_one_body_option_resumes_with_it() {
        let c = Config {
            stress: Some(1.0),
            ..Config::default()
        };
        assert!(!c.one_body_stresslet, "the default");
        let old = run_toml_without(&c, "one_body_stresslet");
        assert!(Config::from_run_toml(&old).unwrap().one_body_stresslet);
        assert!(!Config::from_toml_str(&old).unwrap().one_body_stresslet);
    }

    #[test]
    fn the_cg_tolerance_is_a_relative_residual_and_older_runs_resume_with_theirs() {
        for bad_value in [0.0, 1.0, -1e-8, f64::NAN, f64::INFINITY] {
            let c = Config {
                stress: Some(1.0),
                cg_tolerance: bad_value,
                ..Config::default()
            };
            let msg = c.validate().unwrap_err().to_string();
            assert!(msg.contains("cg_tolerance"), "{bad_value}: {msg}");
        }
        let c = Config {
            stress: Some(1.0),
            cg_tolerance: 1e-7,
            ..Config::default()
        };
        c.validate().unwrap();
        let written = Config::from_run_toml(&c.to_run_toml().unwrap()).unwrap();
        assert_eq!(written.cg_tolerance, 1e-7, "run.toml records it");
        let old = run_toml_without(&c, "cg_tolerance");
        assert_eq!(
            Config::from_run_toml(&old).unwrap().cg_tolerance,
            LEGACY_CG_TOLERANCE
        );
    }

    #[test]
    fn the_predictor_tolerance_is_recorded_and_older_runs_solve_every_stage_alike() {
        for bad_value in [0.0, 1.0, -1e-3, f64::NAN] {
            let c = Config {
                stress: Some(1.0),
                predictor_cg_tolerance: bad_value,
                ..Config::default()
            };
            let msg = c.validate().unwrap_err().to_string();
            assert!(msg.contains("predictor_cg_tolerance"), "{bad_value}: {msg}");
        }
        let c = Config {
            stress: Some(1.0),
            cg_tolerance: 1e-7,
            predictor_cg_tolerance: 2e-3,
            ..Config::default()
        };
        let written = Config::from_run_toml(&c.to_run_toml().unwrap()).unwrap();
        assert_eq!(written.predictor_cg_tolerance, 2e-3, "run.toml records it");
        // A run from before the key solved its first stages at its own cg_tolerance.
        let old = run_toml_without(&c, "predictor_cg_tolerance");
        assert_eq!(
            Config::from_run_toml(&old).unwrap().predictor_cg_tolerance,
            1e-7
        );
        // One from before either key, at the old stopping rule.
        let older: String = old
            .lines()
            .filter(|l| !l.starts_with("cg_tolerance"))
            .map(|l| format!("{l}\n"))
            .collect();
        let resumed = Config::from_run_toml(&older).unwrap();
        assert_eq!(resumed.cg_tolerance, LEGACY_CG_TOLERANCE);
        assert_eq!(resumed.predictor_cg_tolerance, LEGACY_CG_TOLERANCE);
        assert_eq!(
            Config::default().predictor_cg_tolerance,
            DEFAULT_PREDICTOR_CG_TOLERANCE
        );
    }

    #[test]
    fn unknown_keys_and_bad_values_are_refused() {
        assert!(Config::from_toml_str("particle = 3").is_err());
        let c = Config {
            stress: Some(1.0),
            xi_max: -0.1,
            ..Config::default()
        };
        let msg = c.validate().unwrap_err().to_string();
        assert!(msg.contains("xi_max"), "{msg}");
        let c = Config::default();
        assert!(c.validate().is_err(), "no control given");
        let c = Config {
            stress: Some(1.0),
            rate: Some(1.0),
            ..Config::default()
        };
        assert!(c.validate().is_err());
        let c = Config {
            stress: Some(1.0),
            phi: 0.9,
            ..Config::default()
        };
        assert!(c.validate().is_err());
    }

    #[test]
    fn kn_auto_multiplies_the_default_by_the_factor_of_the_dimension_and_round_trips() {
        for (dim, factor) in [(2, KN_AUTO_FACTOR[0]), (3, KN_AUTO_FACTOR[1])] {
            let text = format!("dim = {dim}\nphi = 0.5\nstress = 10\nkn = \"auto\"\n");
            let c = Config::from_toml_str(&text).unwrap();
            assert_eq!(c.kn_rule, KnRule::Auto);
            c.validate().unwrap();
            let default = Config {
                kn_rule: KnRule::Stress,
                ..c.clone()
            };
            assert!(
                (c.kn_value() - factor * default.kn_value()).abs() < 1e-9,
                "{dim}D"
            );
            assert!(factor > 1.0);
            let resolved = c.resolved();
            let back = Config::from_run_toml(&resolved.to_run_toml().unwrap()).unwrap();
            assert_eq!(back, resolved);
            back.validate().unwrap();
            // A stiffness of its own beside the rule is refused.
            let both = Config { kn: Some(1.0), ..c };
            let e = both.validate().unwrap_err().to_string();
            assert!(e.contains("kn") && e.contains("not both"), "{e}");
        }
        let e = Config::from_toml_str("stress = 1\nkn = \"stiff\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("auto"), "{e}");
    }

    #[test]
    fn kn_scales_with_stress() {
        let c = Config {
            stress: Some(10.0),
            ..Config::default()
        };
        assert!((c.kn_value() - 10_000.0 / (6.0 * PI)).abs() < 1e-9);
    }
}
