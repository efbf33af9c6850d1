//! The state of a simulation and one time step: neighbours → contacts → velocity solve →
//! stress (and the shear rate under stress control) → advance.
//!
//! Inertialess motion: `R (U − U∞) = F_C + γ̇ F_E`. The velocity is split `q = q0 + γ̇ q1`
//! where `q0` answers the springs and `q1` the imposed flow; the stress is then affine in γ̇,
//! `σ = Σ0 + γ̇ Σ1`, and stress control picks `γ̇ = (σ̃ − Σ0_xy)/Σ1_xy` every step.
//! Time stepping: `dt` from the largest non-affine displacement; explicit Euler (first order)
//! or a two-stage predictor–corrector, Heun or midpoint (second order), chosen by
//! `integrator` ([`Simulation::step`]).
//!
//! Fidelity levels: at `drag` the solve sees one-body drag and the contact dashpots only
//! ([`DragSolver`]). At `normal` and `full` every pair with reduced gap `0 ≤ ξ < ξ_max` also
//! lubricates (`X^A`; plus `Y^A, Y^B, Y^C` at `full`), the contact dashpots take the
//! lubrication tensor structure (apps/suspension/docs/model.md), and the sparse solver of
//! [`crate::sparse_hydro`] factorises the matrix once per step for both right-hand sides.

use crate::config::{Config, Control, Fidelity, Integrator};
use crate::contact::{relative_velocity, Contact, ContactLaw, ContactMemory};
use crate::error::SimError;
use crate::frame::{Frame, Interaction, InteractionKind};
use crate::geometry::NeighborList;
use crate::hydro::{DragSolver, HydroProblem, PairResistance, ResistanceSolver, TensorPair};
use crate::init::{initial, LARGE};
use crate::lubrication::{
    contact_dashpot, pair_resistance_delta, pair_stresslet, DashpotModel, LubricationLevel,
};
use crate::output::BlockStart;
use crate::run::JamWatch;
use crate::space::{Gen, Space};
use crate::sparse_hydro::SparseSolver;
use graph_persistence::PeriodicBox;
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use std::f64::consts::PI;
use std::time::Instant;

/// A pair with an open gap inside the lubrication range, `0 ≤ ξ < ξ_max`.
#[derive(Clone, Copy, Debug)]
pub struct GapPair<S: Space> {
    /// First particle.
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// Lattice shift of j's image seen from i.
    pub shift: [i32; 3],
    /// Unit normal from i to j.
    pub n: S::Vector,
    /// Reduced gap `ξ = 2h/(a_i+a_j)`.
    pub xi: f64,
    /// Radius of i.
    pub ai: f64,
    /// Radius of j.
    pub aj: f64,
}

/// How the `normal`/`full` levels treat pairs (resolved from the configuration).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LubricationSetup {
    /// Modes of the lubricating gaps.
    pub level: LubricationLevel,
    /// Modes of the contact dashpots (tangential ones only where the scene has friction or
    /// shear-mode lubrication, and `tangential_dashpot` is on).
    pub dashpot_level: LubricationLevel,
    /// Contact dashpot model (relaxation time, or frozen lubrication when t_r < 0).
    pub dashpot: DashpotModel,
    /// Lubrication range in reduced gap.
    pub xi_max: f64,
    /// Regularisation δ.
    pub delta: f64,
    /// Whether rotations are unknowns of the solve (not when μ = 0 at `normal`, unless
    /// `solve_all_dofs`).
    pub rotations: bool,
}

impl LubricationSetup {
    /// The setup a configuration runs with; `None` at the drag level.
    pub fn from_config(config: &Config) -> Option<Self> {
        let level = match config.fidelity {
            Fidelity::Drag => return None,
            Fidelity::Normal => LubricationLevel::Normal,
            Fidelity::Full => LubricationLevel::Full,
        };
        // Rotations matter when something exerts a torque: friction, or the shear modes.
        let needed = level.tangential() || config.mu > 0.0;
        let rotations = needed || config.solve_all_dofs;
        let dashpot_level = if config.tangential_dashpot && needed {
            LubricationLevel::Full
        } else {
            LubricationLevel::Normal
        };
        Some(LubricationSetup {
            level,
            dashpot_level,
            dashpot: DashpotModel::from_relaxation_time(config.kn_value(), config.relaxation_time),
            xi_max: config.xi_max,
            delta: config.delta,
            rotations,
        })
    }
}

/// Wall time spent in the phases of [`Simulation::compute`], accumulated over the run (for
/// the cost tables; a few `Instant::now()` calls per step).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    /// Neighbour list, pair classification, contact and lubrication coefficients.
    pub pairs: f64,
    /// Assembly of the resistance matrix and its factorisation (`prepare`).
    pub prepare: f64,
    /// The solves of both right-hand sides.
    pub solve: f64,
    /// The whole of `compute` (the three above plus stress, shear rate and bookkeeping).
    pub total: f64,
}

/// What [`Simulation::advance_to`] tells its callback.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// The state was just computed (before the step from it).
    Computed,
    /// The state just computed is at the next frame's strain (right after its `Computed`).
    Frame,
    /// A step was just taken; its end is not computed yet (what a checkpoint keeps).
    /// `jam_block`: the start of the jamming test's block under way.
    Stepped {
        /// [`JamWatch::block_start`] of the guards' watch.
        jam_block: Option<BlockStart>,
    },
}

/// Why [`Simulation::advance_to`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The end strain was reached.
    End,
    /// The guards' [`JamWatch`] closed a jammed block.
    Jammed,
    /// `max_steps` or `max_wall`, short of the end strain.
    Guard,
    /// The step count reached `halt_at_step`.
    Halted,
}

/// What ends [`Simulation::advance_to`] before its end strain.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Guards {
    /// The jamming test, observed after every step (its block carries over calls).
    pub jam: Option<JamWatch>,
    /// Stop after this many steps of the call (short of the end strain).
    pub max_steps: Option<u64>,
    /// Stop after this many seconds of the call (short of the end strain).
    pub max_wall: Option<f64>,
    /// Stop once the step count reaches this, wherever the strain is (ahead of the jamming
    /// test and the other guards).
    pub halt_at_step: Option<u64>,
}

/// The flow's strain rate per unit γ̇ for `u∞ = γ̇ y x̂`.
fn strain_unit() -> Matrix3<f64> {
    let mut e = Matrix3::zeros();
    e[(0, 1)] = 0.5;
    e[(1, 0)] = 0.5;
    e
}

/// The fraction of the step over which a stage of a two-stage step makes the springs
/// implicit: each spring acts as a dashpot `k ā θ Δt`. With θ = 1/2 a linear spring is
/// integrated by the trapezoidal rule (second order, stable at any step), whatever the first
/// stage did ([`Simulation::step`]).
pub const STAGE_SPRING_FRACTION: f64 = 0.5;

/// A two-stage step is rejected and retried shorter when its displacement (largest
/// non-affine particle displacement, or strain) passes this multiple of `disp_max`: the
/// velocities grew that much within the step ([`Simulation::step`]). Flowing states stay
/// near 1.
pub const REJECT_GROWTH: f64 = 2.0;
/// Rejections of one step at most; the last try is taken whatever its displacement.
pub const MAX_REJECTIONS: usize = 20;

/// The longest step over which the springs are made implicit, in units of the fastest
/// contact relaxation time `1 / relax_rate` ([`StepState::relax_rate`]): the springs' dashpots
/// `k ā Δt` then stay within 10⁶ of the contacts' own resistance, where the factorisation of
/// the resistance matrix holds. The relaxation is the spring's against the contact's drag,
/// without the dashpots that make the springs implicit (with them it is the step itself,
/// and the cap would grow with it). Flowing runs take far shorter steps (every row of the
/// extremes table gives the same rheology bit for bit with and without the cap), so only a
/// jammed state, whose step the displacement bound would let grow without end, meets it.
pub const SPRING_DT_MAX_RELAXATIONS: f64 = 1e6;

/// A two-stage explicit Runge–Kutta scheme: the second stage is evaluated at
/// `x + c Δt U₀`, the step is `Δt (b₁ U₀ + b₂ U₁)`.
#[derive(Clone, Copy, Debug)]
struct Tableau {
    c: f64,
    b1: f64,
    b2: f64,
}

impl Tableau {
    const HEUN: Tableau = Tableau {
        c: 1.0,
        b1: 0.5,
        b2: 0.5,
    };
    const MIDPOINT: Tableau = Tableau {
        c: 0.5,
        b1: 0.0,
        b2: 1.0,
    };
}

/// What the second stage of a two-stage step evaluates with: its springs are implicit over
/// `dashpot` (a dashpot `k ā · dashpot`), and their forces are taken back by `back` along the
/// first stage's relative velocities (`k ā · back · v₀` off each spring force).
struct SecondStage<'a, S: Space> {
    /// The step being taken (recorded as the evaluation's `spring_dt`).
    step: f64,
    dashpot: f64,
    back: f64,
    velocity: &'a [Gen<S>],
    rate: f64,
}

/// A contact of the first stage as the stretches advance from it: its tangential stretch
/// (zero unless frictional) and tangential relative velocity, in its own geometry.
struct FirstStage<S: Space> {
    pair: (usize, usize),
    stretch: S::Vector,
    sliding_velocity: S::Vector,
}

enum Near<S: Space> {
    Contact(Contact<S>),
    Gap(GapPair<S>),
}

/// What one evaluation of the current configuration found.
#[derive(Clone, Debug)]
pub struct StepState<S: Space> {
    /// Contacts, sorted by `(i, j)`.
    pub contacts: Vec<Contact<S>>,
    /// Lubricating gaps, sorted by `(i, j)` (empty at the drag level).
    pub gaps: Vec<GapPair<S>>,
    /// Tensor pairs of the `normal`/`full` solve: the contacts' dashpots in contact order,
    /// then the gaps in gap order (empty at the drag level).
    pub tensor: Vec<TensorPair>,
    /// Rate-independent disturbance velocities (answering the springs).
    pub q0: Vec<Gen<S>>,
    /// Disturbance velocities per unit γ̇ (answering the imposed flow).
    pub q1: Vec<Gen<S>>,
    /// Disturbance velocities `q0 + γ̇ q1` (`U − U∞`, `Ω − Ω∞`).
    pub velocity: Vec<Gen<S>>,
    /// Shear rate γ̇.
    pub rate: f64,
    /// Rate-independent stress Σ0 (σ0 units, particles only).
    pub stress0: Matrix3<f64>,
    /// Rate-proportional stress per unit γ̇, Σ1 (solvent included).
    pub stress1: Matrix3<f64>,
    /// Total stress `Σ0 + γ̇ Σ1`.
    pub stress: Matrix3<f64>,
    /// Conjugate-gradient iterations of the two solves.
    pub iterations: usize,
    /// Largest spring relaxation rate over contacts, `k ā / (dashpot + reduced drag)` with the
    /// contact's hydrodynamic dashpot only (not those making the springs implicit): the
    /// explicit Euler step must stay below ~2 over it.
    pub relax_rate: f64,
    /// The step over which the springs were made implicit in this evaluation (0: explicit).
    /// Their dashpots are `k ā` times this with euler, times [`STAGE_SPRING_FRACTION`] of it
    /// with the two-stage integrators.
    pub spring_dt: f64,
}

impl<S: Space> StepState<S> {
    fn empty(n: usize) -> Self {
        StepState {
            contacts: Vec::new(),
            gaps: Vec::new(),
            tensor: Vec::new(),
            q0: vec![Gen::zero(); n],
            q1: vec![Gen::zero(); n],
            velocity: vec![Gen::zero(); n],
            rate: 0.0,
            stress0: Matrix3::zeros(),
            stress1: Matrix3::zeros(),
            stress: Matrix3::zeros(),
            iterations: 0,
            relax_rate: 0.0,
            spring_dt: 0.0,
        }
    }

    /// Number of frictional contacts.
    pub fn frictional(&self) -> usize {
        self.contacts.iter().filter(|c| c.frictional).count()
    }

    /// Largest overlap.
    pub fn max_overlap(&self) -> f64 {
        self.contacts.iter().map(|c| c.overlap).fold(0.0, f64::max)
    }

    /// Mean overlap over contacts (0 without contacts).
    pub fn mean_overlap(&self) -> f64 {
        if self.contacts.is_empty() {
            0.0
        } else {
            self.contacts.iter().map(|c| c.overlap).sum::<f64>() / self.contacts.len() as f64
        }
    }

    /// Largest non-affine translational speed.
    pub fn max_speed(&self) -> f64 {
        self.velocity
            .iter()
            .map(|g| S::norm2(g.v))
            .fold(0.0, f64::max)
            .sqrt()
    }
}

/// The full dynamical state of a run (what a checkpoint holds) and its machinery.
pub struct Simulation<S: Space> {
    /// Resolved configuration.
    config: Config,
    /// Contact law.
    law: ContactLaw,
    /// Radii.
    radii: Vec<f64>,
    /// Positions in the primary cell.
    positions: Vec<S::Vector>,
    /// Orientations.
    orientations: Vec<S::Orientation>,
    /// Unsheared box.
    box0: PeriodicBox,
    /// Accumulated strain γ.
    strain: f64,
    /// Time (units 6πη0a²/F0).
    time: f64,
    /// Steps taken.
    step: u64,
    /// Tangential stretches of the frictional contacts, sorted by `(i, j)`.
    memory: Vec<ContactMemory<S>>,
    /// Results of the last [`Simulation::compute`].
    state: StepState<S>,
    /// Lubrication treatment (`None` at the drag level).
    lubrication: Option<LubricationSetup>,
    /// Accumulated phase timings of `compute`.
    times: PhaseTimes,
    /// With `implicit_springs`: the step the next [`Simulation::compute`] makes the springs
    /// implicit over (the displacement-limited step of the last state; 0 before the first
    /// step, which is explicit). The step then taken is at most this long.
    spring_dt: f64,
    /// Two-stage steps rejected and retried shorter ([`Simulation::rejected_steps`]).
    rejected_steps: u64,
    neighbors: NeighborList,
    solver: Box<dyn ResistanceSolver<S>>,
    pos3: Vec<[f64; 3]>,
}

/// The tensor pairs of a `normal`/`full` step: each contact's dashpot, with the dashpots
/// `k ā spring_dt` that make its springs implicit added (in contact order; its effective normal
/// and tangential coefficients `X^A_11`, `Y^A_11` are written back into the contact for the
/// frame's normal force and the stability bound), then each gap's lubrication (in gap order).
pub fn tensor_pairs<S: Space>(
    l: &LubricationSetup,
    contacts: &mut [Contact<S>],
    gaps: &[GapPair<S>],
    law: &ContactLaw,
    spring_dt: f64,
) -> Vec<TensorPair> {
    let v3 = |x: S::Vector| Vector3::from(S::to3(x));
    let vort = Vector3::from(S::ang_to3(S::vorticity_unit()));
    let zero = Vector3::zeros();
    let e = strain_unit();
    let mut out = Vec::with_capacity(contacts.len() + gaps.len());
    for c in contacts.iter_mut() {
        let n = v3(c.n);
        let mut dash = contact_dashpot(c.ai, c.aj, n, l.dashpot, l.delta, l.dashpot_level);
        let (gn, gt) = law.spring_dashpots(c, spring_dt);
        if gn > 0.0 || gt > 0.0 {
            dash.add_surface_dashpot(c.ai, c.aj, gn, gt);
        }
        c.gamma_n = dash.xa[0];
        c.gamma_t = dash.ya[0];
        // The dashpot resists the total relative motion: per unit γ̇ the imposed flow moves
        // j's image by r_y x̂ relative to i and turns both with Ω∞.
        let uj = Vector3::new(S::comp(c.r, 1), 0.0, 0.0);
        let r = dash.resist(&zero, &vort, &uj, &vort);
        out.push(TensorPair {
            i: c.i,
            j: c.j,
            resistance: dash,
            rate_forces: [-r[0], -r[1], -r[2], -r[3]],
            stresslet: None,
        });
    }
    for g in gaps {
        let n = v3(g.n);
        let res = pair_resistance_delta(g.ai, g.aj, n, g.xi, l.delta, l.level);
        let st = pair_stresslet(g.ai, g.aj, n, g.xi, l.delta, l.level);
        out.push(TensorPair {
            i: g.i,
            j: g.j,
            resistance: res,
            rate_forces: st.strain_forces(&e),
            stresslet: Some(st),
        });
    }
    out
}

/// Sum of `sym(a ⊗ b)` for 3-vectors.
fn add_sym(m: &mut Matrix3<f64>, a: [f64; 3], b: [f64; 3]) {
    for r in 0..3 {
        for c in 0..3 {
            m[(r, c)] += 0.5 * (a[r] * b[c] + a[c] * b[r]);
        }
    }
}

impl<S: Space> Simulation<S> {
    /// A fresh simulation from the configuration's seed (validated first).
    pub fn new(config: &Config) -> Result<Self, SimError> {
        config.validate()?;
        if config.dim != S::DIM {
            return Err(SimError::Config {
                key: "dim".into(),
                message: format!(
                    "simulation built for {}D, config says {}",
                    S::DIM,
                    config.dim
                ),
            });
        }
        let init = initial::<S>(config.particles, config.phi, config.seed)?;
        let positions = init.positions.iter().map(|&p| S::from3(p)).collect();
        Self::from_parts(
            config,
            init.radii,
            positions,
            None,
            init.bx,
            0.0,
            0.0,
            0,
            Vec::new(),
        )
    }

    /// Sets the initial guesses of the next velocity solves (restored from a checkpoint so that
    /// a resumed run repeats the uninterrupted one bit for bit).
    pub fn set_guesses(&mut self, q0: Vec<Gen<S>>, q1: Vec<Gen<S>>) {
        if q0.len() == self.len() && q1.len() == self.len() {
            self.state.q0 = q0;
            self.state.q1 = q1;
        }
    }

    /// A simulation of `config` from this one's state (particles, box, strain, time, step
    /// count and contact memory): compares settings from the same state. Its solver starts
    /// afresh (zero initial guesses, an explicit first spring step), so a branch with this
    /// configuration follows the origin closely, not bit for bit; every branch of one state
    /// starts alike, which is what a comparison needs (a checkpoint, not a branch, resumes).
    pub fn branch(&self, config: &Config) -> Result<Self, SimError> {
        Self::from_parts(
            config,
            self.radii.clone(),
            self.positions.clone(),
            Some(self.orientations.clone()),
            self.box0,
            self.strain,
            self.time,
            self.step,
            self.memory.clone(),
        )
    }

    /// A simulation from explicit state (checkpoints, tests).
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        config: &Config,
        radii: Vec<f64>,
        positions: Vec<S::Vector>,
        orientations: Option<Vec<S::Orientation>>,
        box0: PeriodicBox,
        strain: f64,
        time: f64,
        step: u64,
        memory: Vec<ContactMemory<S>>,
    ) -> Result<Self, SimError> {
        let config = config.resolved();
        let n = radii.len();
        if positions.len() != n {
            return Err(SimError::Config {
                key: "particles".into(),
                message: format!("{} positions for {n} radii", positions.len()),
            });
        }
        let amax = radii.iter().cloned().fold(LARGE, f64::max);
        let lubrication = LubricationSetup::from_config(&config);
        // Contacts reach 2 a_max; lubrication reaches ξ_max further, h < ξ_max (a_i+a_j)/2.
        let cutoff = match lubrication {
            None => 2.0 * amax,
            Some(l) => 2.0 * amax * (1.0 + 0.5 * l.xi_max),
        };
        let lmin = box0.lengths()[..S::DIM]
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        // The minimum image is unique within half the box: keep the list radius below it.
        let skin = config.skin.min(0.5 * lmin - cutoff - 1e-9);
        if skin <= 0.05 {
            return Err(SimError::Config {
                key: "particles".into(),
                message: format!(
                    "box side {lmin:.3} is too small for contacts of range {cutoff} (needs > {:.3}); \
                     use more particles",
                    2.0 * (cutoff + 0.05)
                ),
            });
        }
        let law = ContactLaw::from_config(&config);
        let orientations = orientations.unwrap_or_else(|| vec![S::identity(); n]);
        Ok(Simulation {
            law,
            positions,
            orientations,
            box0,
            strain,
            time,
            step,
            memory,
            state: StepState::empty(n),
            neighbors: NeighborList::new(n, cutoff, skin),
            solver: match lubrication {
                None => Box::new(DragSolver::<S>::new()),
                Some(l) => Box::new(
                    SparseSolver::<S>::new(config.solver.resolve(S::DIM, n), l.rotations)
                        .with_cg_tolerance(config.cg_tolerance),
                ),
            },
            lubrication,
            times: PhaseTimes::default(),
            spring_dt: 0.0,
            rejected_steps: 0,
            pos3: vec![[0.0; 3]; n],
            radii,
            config,
        })
    }

    /// The box at the current strain (Lees–Edwards offset `(γ L_y) mod L_x`).
    pub fn sheared_box(&self) -> PeriodicBox {
        self.box0
            .with_strain(self.strain)
            .expect("finite strain on a valid box")
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.radii.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.radii.is_empty()
    }

    /// Resolved configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Contact law.
    pub fn law(&self) -> &ContactLaw {
        &self.law
    }

    /// Radii.
    pub fn radii(&self) -> &[f64] {
        &self.radii
    }

    /// Positions in the primary cell.
    pub fn positions(&self) -> &[S::Vector] {
        &self.positions
    }

    /// Orientations.
    pub fn orientations(&self) -> &[S::Orientation] {
        &self.orientations
    }

    /// The box at zero strain.
    pub fn unsheared_box(&self) -> PeriodicBox {
        self.box0
    }

    /// Accumulated strain γ.
    pub fn strain(&self) -> f64 {
        self.strain
    }

    /// Time (units 6πη0a²/F0).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Tangential stretches of the frictional contacts, sorted by `(i, j)`.
    pub fn memory(&self) -> &[ContactMemory<S>] {
        &self.memory
    }

    /// Results of the last evaluation ([`Simulation::compute`], or a step's second stage).
    pub fn state(&self) -> &StepState<S> {
        &self.state
    }

    /// Lubrication treatment (`None` at the drag level).
    pub fn lubrication(&self) -> Option<LubricationSetup> {
        self.lubrication
    }

    /// Accumulated phase timings of `compute`.
    pub fn times(&self) -> PhaseTimes {
        self.times
    }

    /// The step the next evaluation makes the springs implicit over (`implicit_springs`).
    pub fn spring_dt(&self) -> f64 {
        self.spring_dt
    }

    /// Sets [`Simulation::spring_dt`] (restored from a checkpoint, as [`Simulation::set_guesses`]).
    pub fn set_spring_dt(&mut self, dt: f64) {
        self.spring_dt = dt;
    }

    /// The resistance solver (for residual checks).
    pub fn solver(&self) -> &dyn ResistanceSolver<S> {
        self.solver.as_ref()
    }

    /// Drops what the solver carries between steps beyond the guesses (see
    /// [`ResistanceSolver::restart`]): called at every checkpoint, where a resumed run starts.
    pub fn restart_solver(&mut self) {
        self.solver.restart();
    }

    /// Evaluates the current configuration: contacts, velocities, stress and shear rate.
    pub fn compute(&mut self) -> Result<(), SimError> {
        self.evaluate(None, self.config.cg_tolerance)
    }

    /// Where the iterative solves stop in the first evaluation of a step that is not a
    /// frame: [`Config::predictor_cg_tolerance`] for midpoint, whose step takes only the
    /// second stage's velocities; `cg_tolerance` for the integrators that use the first's.
    fn first_stage_tolerance(&self) -> f64 {
        match self.config.integrator {
            Integrator::Midpoint => self.config.predictor_cg_tolerance,
            Integrator::Euler | Integrator::Heun => self.config.cg_tolerance,
        }
    }

    /// [`Simulation::compute`], or the second stage of a two-stage step, with the iterative
    /// solves stopping at `cg_tolerance`.
    fn evaluate(
        &mut self,
        stage: Option<SecondStage<'_, S>>,
        cg_tolerance: f64,
    ) -> Result<(), SimError> {
        let clock = std::time::Instant::now();
        self.solver.set_cg_tolerance(cg_tolerance);
        let bx = self.sheared_box();
        let (mut contacts, gaps) = self.interactions(&bx, stage.as_ref());
        // The step the springs are implicit over (0: explicit), and the time of the dashpot
        // `k ā · dashpot` that makes them so: the whole step with euler, a fraction of it in
        // the stages of the two-stage integrators.
        let (spring_dt, dashpot) = match &stage {
            _ if !self.config.implicit_springs => (0.0, 0.0),
            None => (self.spring_dt, self.spring_dt * self.stage_fraction()),
            Some(s) => (s.step, s.dashpot),
        };
        let mut st = std::mem::replace(&mut self.state, StepState::empty(0));
        let tensor = self.solve(&mut contacts, &gaps, dashpot, &mut st, clock)?;
        let (sig0, sig1) = self.stress(&bx, &contacts, &tensor, &st);

        let rate = match self.config.control() {
            Control::Stress(target) => (target - sig0[(0, 1)]) / sig1[(0, 1)],
            Control::Rate(r) => r,
        };
        if !rate.is_finite() {
            return Err(SimError::Unstable {
                strain: self.strain,
                message: format!("shear rate became {rate}"),
            });
        }
        st.velocity.clear();
        st.velocity
            .extend(st.q0.iter().zip(&st.q1).map(|(a, b)| a.axpy(rate, b)));
        st.rate = rate;
        st.stress0 = sig0;
        st.stress1 = sig1;
        st.stress = sig0 + sig1 * rate;
        // Against the drag alone: the dashpots that made the springs implicit would make the
        // rate ~ 1/dashpot, and the step capped by it (`next_spring_dt`) could grow unbounded.
        st.relax_rate = contacts
            .iter()
            .map(|c| {
                let reduced = c.ai * c.aj / (c.ai + c.aj);
                let (gn, gt) = self.law.spring_dashpots(c, dashpot);
                let drag_n = (c.gamma_n - gn).max(0.0);
                let drag_t = (c.gamma_t - gt).max(0.0);
                let normal = self.law.kn * c.abar / (drag_n + reduced);
                let tangential = self.law.kt * c.abar / (drag_t + reduced / 1.75);
                normal.max(tangential)
            })
            .fold(0.0, f64::max);
        st.spring_dt = spring_dt;
        st.contacts = contacts;
        st.gaps = gaps;
        st.tensor = tensor;
        let worst = st.max_overlap();
        let speed = st.max_speed();
        self.state = st;
        if !speed.is_finite() || worst > 1.0 {
            return Err(SimError::Unstable {
                strain: self.strain,
                message: format!(
                    "largest overlap {worst:.3} a, largest speed {speed:.3e}; try a stiffer \
                     kn or a smaller disp_max"
                ),
            });
        }
        self.times.total += clock.elapsed().as_secs_f64();
        Ok(())
    }

    /// The pairs of the current configuration in `bx`: contacts (stretches carried from the
    /// memory) and, with lubrication, the gaps within range, both in the sorted order of the
    /// pair list. A second stage takes its springs back along the first stage's motion.
    fn interactions(
        &mut self,
        bx: &PeriodicBox,
        stage: Option<&SecondStage<'_, S>>,
    ) -> (Vec<Contact<S>>, Vec<GapPair<S>>) {
        for (p, x) in self.pos3.iter_mut().zip(&self.positions) {
            *p = S::to3(*x);
        }
        self.neighbors.update(bx, &self.pos3);
        let pos3 = &self.pos3;
        let radii = &self.radii;
        let memory = &self.memory;
        let law = self.law;
        let lub = self.lubrication;
        let classify = |&(i, j): &(u32, u32)| {
            let (iu, ju) = (i as usize, j as usize);
            let (r3, shift) = bx.minimum_image(pos3[iu], pos3[ju]);
            let d2 = r3[0] * r3[0] + r3[1] * r3[1] + r3[2] * r3[2];
            let (ai, aj) = (radii[iu], radii[ju]);
            let reach = ai + aj;
            if d2 >= reach * reach {
                let l = lub?;
                let far = reach * (1.0 + 0.5 * l.xi_max);
                if d2 >= far * far {
                    return None;
                }
                let dist = d2.sqrt();
                return Some(Near::Gap(GapPair {
                    i: iu,
                    j: ju,
                    shift,
                    n: S::from3(r3) * (1.0 / dist),
                    xi: (2.0 * (dist - reach) / reach).max(0.0),
                    ai,
                    aj,
                }));
            }
            let dist = d2.sqrt();
            if dist <= 0.0 {
                return None;
            }
            let carried = memory
                .binary_search_by(|m| (m.i, m.j).cmp(&(i, j)))
                .ok()
                .map(|k| memory[k].stretch);
            Some(Near::Contact(law.evaluate::<S>(
                iu,
                ju,
                shift,
                S::from3(r3),
                dist,
                ai,
                aj,
                carried,
            )))
        };
        // On one thread the pool would only add a hand-over to its worker per evaluation
        // (measured: a fifth of this function's time in 2D); the order is the same either way.
        let pairs = &self.neighbors.pairs;
        let near: Vec<Near<S>> = if rayon::current_num_threads() > 1 {
            pairs.par_iter().filter_map(classify).collect()
        } else {
            pairs.iter().filter_map(classify).collect()
        };
        let mut contacts: Vec<Contact<S>> = Vec::with_capacity(near.len());
        let mut gaps: Vec<GapPair<S>> = Vec::new();
        for p in near {
            match p {
                Near::Contact(c) => contacts.push(c),
                Near::Gap(g) => gaps.push(g),
            }
        }
        if let Some(s) = stage.filter(|s| s.back > 0.0) {
            // The springs as they were `back` earlier along the first stage's motion (the
            // evaluated stretch itself is kept: the memory update starts from it).
            for c in contacts.iter_mut() {
                let v = relative_velocity::<S>(c.n, c.ai, c.aj, &s.velocity[c.i], &s.velocity[c.j])
                    + c.affine * s.rate;
                let (gn, gt) = law.spring_dashpots(c, s.back);
                c.fn_spring += gn * S::dot(c.n, v);
                if gt > 0.0 {
                    c.ft_spring -= c.tangential(v) * gt;
                }
            }
        }
        (contacts, gaps)
    }

    /// The velocity solves into `st.q0` (answering the springs) and `st.q1` (per unit γ̇),
    /// with the contacts' dashpots (plus `k ā · dashpot` for implicit springs, written back
    /// into the contacts) and, with lubrication, the gaps; returns the tensor pairs of the
    /// `normal`/`full` solve (empty at the drag level). Times its phases from `clock`.
    fn solve(
        &mut self,
        contacts: &mut [Contact<S>],
        gaps: &[GapPair<S>],
        dashpot: f64,
        st: &mut StepState<S>,
        clock: std::time::Instant,
    ) -> Result<Vec<TensorPair>, SimError> {
        let n = self.len();
        // Right-hand sides: springs; imposed flow per unit γ̇.
        let mut rhs0 = vec![Gen::<S>::zero(); n];
        for c in contacts.iter() {
            c.scatter(c.spring_force(), &mut rhs0);
        }
        st.q0.resize(n, Gen::zero());
        st.q1.resize(n, Gen::zero());
        let mut rhs1 = vec![Gen::<S>::zero(); n];
        let law = self.law;
        match self.lubrication {
            None => {
                for c in contacts.iter_mut() {
                    let (gn, gt) = law.spring_dashpots(c, dashpot);
                    c.gamma_n += gn;
                    c.gamma_t += gt;
                }
                let pairs: Vec<PairResistance<S>> = contacts
                    .iter()
                    .filter(|c| c.gamma_n > 0.0 || c.gamma_t > 0.0)
                    .map(|c| PairResistance {
                        i: c.i,
                        j: c.j,
                        n: c.n,
                        ai: c.ai,
                        aj: c.aj,
                        normal: c.gamma_n,
                        tangential: c.gamma_t,
                        affine: c.affine,
                    })
                    .collect();
                self.solver.prepare(&HydroProblem {
                    radii: &self.radii,
                    pairs: &pairs,
                    tensor_pairs: &[],
                })?;
                self.solver.add_rate_forces(&mut rhs1);
                let s0 = self.solver.solve(&rhs0, &mut st.q0)?;
                let s1 = self.solver.solve(&rhs1, &mut st.q1)?;
                st.iterations = s0.iterations + s1.iterations;
                Ok(Vec::new())
            }
            Some(l) => {
                let tensor = tensor_pairs(&l, contacts, gaps, &law, dashpot);
                let t1 = clock.elapsed().as_secs_f64();
                self.solver.prepare(&HydroProblem {
                    radii: &self.radii,
                    pairs: &[],
                    tensor_pairs: &tensor,
                })?;
                let t2 = clock.elapsed().as_secs_f64();
                self.solver.add_rate_forces(&mut rhs1);
                let (s0, s1) = self
                    .solver
                    .solve_both(&rhs0, &mut st.q0, &rhs1, &mut st.q1)?;
                let t3 = clock.elapsed().as_secs_f64();
                self.times.pairs += t1;
                self.times.prepare += t2 - t1;
                self.times.solve += t3 - t2;
                st.iterations = s0.iterations + s1.iterations;
                Ok(tensor)
            }
        }
    }

    /// The stress `(Σ0, Σ1)` of the velocities solved in `st` (σ0 units; Σ1 per unit γ̇,
    /// solvent included): contacts, hydrodynamic stresslets, the one-body stresslet.
    fn stress(
        &self,
        bx: &PeriodicBox,
        contacts: &[Contact<S>],
        tensor: &[TensorPair],
        st: &StepState<S>,
    ) -> (Matrix3<f64>, Matrix3<f64>) {
        let mut sig0 = Matrix3::zeros();
        let mut sig1 = Matrix3::zeros();
        if self.lubrication.is_none() {
            // Contact stress: springs + dashpots.
            for c in contacts {
                let v0 = relative_velocity::<S>(c.n, c.ai, c.aj, &st.q0[c.i], &st.q0[c.j]);
                let v1 =
                    relative_velocity::<S>(c.n, c.ai, c.aj, &st.q1[c.i], &st.q1[c.j]) + c.affine;
                let f0 = c.spring_force() + c.dashpot_force(v0);
                let f1 = c.dashpot_force(v1);
                let r = S::to3(c.r);
                add_sym(&mut sig0, r, S::to3(f0));
                add_sym(&mut sig1, r, S::to3(f1));
            }
        } else {
            // Contact stress: springs + the tensor dashpots (the gaps' stress is their
            // stresslets, below).
            for (c, tp) in contacts.iter().zip(tensor) {
                let f0 = tp.forces::<S>(&st.q0[c.i], &st.q0[c.j], 0.0);
                let f1 = tp.forces::<S>(&st.q1[c.i], &st.q1[c.j], 1.0);
                let r = S::to3(c.r);
                let spring = Vector3::from(S::to3(c.spring_force()));
                add_sym(&mut sig0, r, (spring + f0[0]).into());
                add_sym(&mut sig1, r, f1[0].into());
            }
        }
        // Hydrodynamic stresslets, solvent.
        let volume = bx.volume();
        let scale = 6.0 * PI / volume;
        sig0 += self.solver.stresslet_sum(&st.q0, 0.0);
        sig1 += self.solver.stresslet_sum(&st.q1, 1.0);
        if self.config.one_body_stresslet {
            // (20/3)πη0 a³ E∞ per sphere, (10/9) a³ E∞ in units of 6πη0, with E_xy = γ̇/2.
            let e = 0.5 * 10.0 / 9.0 * self.radii.iter().map(|a| a * a * a).sum::<f64>();
            sig1[(0, 1)] += e;
            sig1[(1, 0)] += e;
        }
        sig0 *= scale;
        sig1 *= scale;
        // Solvent: 2 η0 E∞, i.e. σ_xy = γ̇ in σ0 units.
        sig1[(0, 1)] += 1.0;
        sig1[(1, 0)] += 1.0;
        (sig0, sig1)
    }

    /// The time step for the state last computed: the largest non-affine displacement and the
    /// strain per step at most `disp_max`, and within the spring stability bound — or, when
    /// the springs were implicit over a step, at most that step.
    pub fn choose_dt(&self) -> f64 {
        let mut dt = self.displacement_dt();
        if self.state.spring_dt > 0.0 {
            dt = dt.min(self.state.spring_dt);
        } else if self.state.relax_rate > 0.0 {
            dt = dt.min(self.config.dt_stability / self.state.relax_rate);
        }
        if !dt.is_finite() {
            // Nothing moves: no contacts, no flow. Take a step of unit time.
            dt = 1.0;
        }
        dt
    }

    /// The longest step keeping the largest non-affine displacement and the strain per step
    /// within `disp_max` (infinite when nothing moves).
    fn displacement_dt(&self) -> f64 {
        let d = self.config.disp_max_value();
        let mut dt = f64::INFINITY;
        let speed = self.state.max_speed();
        if speed > 0.0 {
            dt = d / speed;
        }
        if self.state.rate != 0.0 {
            dt = dt.min(d / self.state.rate.abs());
        }
        dt
    }

    /// Advances by `dt` with the velocities last computed (an explicit Euler step, whatever
    /// `integrator` says: [`Simulation::step`] takes the configured one). When `land_on` is
    /// given and the strain would pass it, the step is shortened to end exactly there.
    pub fn advance(&mut self, mut dt: f64, land_on: Option<f64>) {
        if self.config.implicit_springs {
            self.spring_dt = self.next_spring_dt(dt);
        }
        let rate = self.state.rate;
        let mut new_strain = self.strain + rate * dt;
        if let Some(target) = land_on {
            if rate > 0.0 && self.strain < target && new_strain >= target {
                dt = (target - self.strain) / rate;
                new_strain = target;
            }
        }
        self.euler_move(dt, new_strain);
        self.step += 1;
    }

    /// One step of `dt` by the configured integrator, from the state last computed (as
    /// [`Simulation::advance`] for `euler`). The two-stage integrators evaluate once more
    /// inside the step, which can fail (as [`Simulation::compute`]); the simulation is then
    /// left mid-step and is not to be continued. Afterwards [`Simulation::state`] holds the
    /// last evaluation, which for a two-stage step is its second stage, not the new state.
    ///
    /// A two-stage step: the first stage is the evaluation at the start `x₀` (velocities
    /// `U₀`, rate `γ̇₀`), the second at `x₀ + c Δt U₀` (`U₁`, `γ̇₁`), and the step is
    /// `x₁ = x₀ + Δt (b₁ U₀ + b₂ U₁)` — Heun `c = 1, b = (½, ½)`, midpoint `c = ½, b = (0, 1)`.
    /// The strain advances by `Δt (b₁ γ̇₀ + b₂ γ̇₁)`, so `σ̃ Δt / Δγ` is the step's viscosity,
    /// and the tangential stretches by the same combination of the relative velocities
    /// (projected and capped on the Coulomb cone at the next evaluation, as with euler).
    /// With implicit springs each stage adds the dashpots `k ā θ h` (θ =
    /// [`STAGE_SPRING_FRACTION`], h the predicted step in the first stage, `Δt` in the
    /// second), and the second stage takes its spring forces back by `k ā β v₀` with
    /// `β = θ Δt + (b₁/b₂) θ h`: the combination that keeps the step second order and turns
    /// into the trapezoidal rule for a linear spring (`tests/integrators.rs`).
    pub fn step(&mut self, dt: f64, land_on: Option<f64>) -> Result<(), SimError> {
        match self.config.integrator {
            Integrator::Euler => {
                self.advance(dt, land_on);
                Ok(())
            }
            Integrator::Heun => self.two_stage_step(dt, land_on, Tableau::HEUN),
            Integrator::Midpoint => self.two_stage_step(dt, land_on, Tableau::MIDPOINT),
        }
    }

    /// A two-stage step of at most `dt`, shortened until its displacement stays within
    /// [`REJECT_GROWTH`] × `disp_max`. The step is chosen from the first stage's
    /// velocities; where they grow several-fold within it (a state stiffening as it
    /// shear-jams), the full step taken with the second stage's velocities would overshoot
    /// and the run blow up. A rejected step restores the start, recomputes it with the
    /// shorter step and tries again (at most [`MAX_REJECTIONS`] times; counted in
    /// [`Simulation::rejected_steps`]). Where no step is rejected the result is that of one
    /// two-stage step.
    fn two_stage_step(
        &mut self,
        mut dt: f64,
        land_on: Option<f64>,
        tab: Tableau,
    ) -> Result<(), SimError> {
        for _ in 0..MAX_REJECTIONS {
            match self.two_stage(dt, land_on, tab, true)? {
                None => return Ok(()),
                Some(shorter) => {
                    self.rejected_steps += 1;
                    if self.config.implicit_springs {
                        self.spring_dt = self.capped_spring_dt(shorter);
                    }
                    self.evaluate(None, self.first_stage_tolerance())?;
                    dt = shorter.min(self.choose_dt());
                }
            }
        }
        self.two_stage(dt, land_on, tab, false).map(drop)
    }

    /// Steps rejected and retried shorter by the two-stage integrators since the start of
    /// this simulation object (not carried by checkpoints).
    pub fn rejected_steps(&self) -> u64 {
        self.rejected_steps
    }

    /// Shears to strain `end` (landing there), one [`Simulation::step`] of the configured
    /// integrator per state computed, telling `on` of each [`Event`], until the end or a
    /// [`Stop`] of the `guards`. A frame is due where the strain reaches the next of `frames`
    /// (increasing strains, each landed on; to round-off, relative beyond unit strain). While
    /// frames remain, the end state is computed as well, and is a frame if one is due there.
    /// With midpoint, a state that is not a frame is solved only to
    /// [`Config::predictor_cg_tolerance`] (its velocities serve the step, not the record).
    pub fn advance_to<E: From<SimError>>(
        &mut self,
        end: f64,
        frames: impl IntoIterator<Item = f64>,
        guards: &mut Guards,
        mut on: impl FnMut(&mut Self, Event) -> Result<(), E>,
    ) -> Result<Stop, E> {
        let started = Instant::now();
        let first_step = self.step;
        let mut frames = frames.into_iter();
        let mut next = frames.next();
        let due = |strain: f64, next: Option<f64>| {
            next.is_some_and(|f| strain >= f - 1e-9 * f.abs().max(1.0))
        };
        while self.strain < end - 1e-12 {
            // A frame is solved to `cg_tolerance`, whatever the step does with it.
            let framed = due(self.strain, next);
            let tolerance = if framed {
                self.config.cg_tolerance
            } else {
                self.first_stage_tolerance()
            };
            self.evaluate(None, tolerance)?;
            on(self, Event::Computed)?;
            if framed {
                on(self, Event::Frame)?;
                next = frames.next();
            }
            let target = next.map_or(end, |f| f.min(end));
            let dt = self.choose_dt();
            self.step(dt, Some(target))?;
            let jammed = guards
                .jam
                .as_mut()
                .is_some_and(|w| w.observe(self.step, self.time, self.strain));
            let jam_block = guards.jam.and_then(|w| w.block_start());
            on(self, Event::Stepped { jam_block })?;
            if guards.halt_at_step.is_some_and(|m| self.step >= m) {
                return Ok(Stop::Halted);
            }
            if jammed {
                return Ok(Stop::Jammed);
            }
            // A guard ends the call only short of the end (the next step would reach it).
            let guarded = guards
                .max_steps
                .is_some_and(|m| self.step - first_step >= m)
                || guards
                    .max_wall
                    .is_some_and(|m| started.elapsed().as_secs_f64() >= m);
            if guarded && self.strain < end - 1e-12 {
                return Ok(Stop::Guard);
            }
        }
        if next.is_some() {
            self.compute()?;
            on(self, Event::Computed)?;
            if due(self.strain, next) {
                on(self, Event::Frame)?;
            }
        }
        Ok(Stop::End)
    }

    /// The fraction of the predicted step over which the first evaluation of a step makes the
    /// springs implicit.
    fn stage_fraction(&self) -> f64 {
        match self.config.integrator {
            Integrator::Euler => 1.0,
            Integrator::Heun | Integrator::Midpoint => STAGE_SPRING_FRACTION,
        }
    }

    /// The step the next evaluation makes the springs implicit over: the displacement-limited
    /// step of the state last computed (`dt` when nothing moves).
    fn next_spring_dt(&self, dt: f64) -> f64 {
        let next = self.displacement_dt();
        self.capped_spring_dt(if next.is_finite() { next } else { dt })
    }

    /// `dt` capped at [`SPRING_DT_MAX_RELAXATIONS`] relaxation times of the state last computed.
    fn capped_spring_dt(&self, dt: f64) -> f64 {
        // A jammed state barely moves, so the displacement bound lets the step grow without
        // end (10¹³ measured), and with it each spring's dashpot `k ā Δt`, until the
        // resistance matrix is singular to round-off and its factorisation fails before the
        // jamming test's block closes (2D N = 256, φ_A = 0.82, σ̃ = 100 did; the extremes
        // table). Past a few relaxation times the implicit spring is relaxed anyway.
        let rate = self.state.relax_rate;
        if rate > 0.0 {
            dt.min(SPRING_DT_MAX_RELAXATIONS / rate)
        } else {
            dt
        }
    }

    /// Moves by `dt` with the velocities and rate last computed: stretches of the frictional
    /// contacts, positions, orientations, the neighbour list's displacements, time; the strain
    /// becomes `new_strain` (`strain + γ̇ dt`, or where a step lands).
    fn euler_move(&mut self, dt: f64, new_strain: f64) {
        let rate = self.state.rate;
        let ly = self.box0.lengths()[1];
        let st = &self.state;
        // Tangential stretches of frictional contacts grow by the sliding displacement.
        self.memory.clear();
        for c in st.contacts.iter().filter(|c| c.frictional) {
            let v = relative_velocity::<S>(c.n, c.ai, c.aj, &st.velocity[c.i], &st.velocity[c.j])
                + c.affine * rate;
            self.memory.push(ContactMemory {
                i: c.i as u32,
                j: c.j as u32,
                stretch: c.stretch + c.tangential(v) * dt,
            });
        }
        self.strain = new_strain;
        let bx = self.sheared_box();
        let ex = S::ex();
        let omega_inf = S::vorticity_unit() * rate;
        for k in 0..self.positions.len() {
            let x = self.positions[k];
            let y = S::comp(x, 1);
            let u = ex * (rate * (y - 0.5 * ly)) + st.velocity[k].v;
            let moved = S::to3(x + u * dt);
            self.positions[k] = S::from3(bx.wrap(moved).0);
            self.orientations[k] =
                S::rotate(self.orientations[k], omega_inf + st.velocity[k].w, dt);
        }
        self.neighbors
            .record(st.velocity.iter().map(|g| S::to3(g.v * dt)), rate * dt);
        self.time += dt;
    }

    /// A two-stage step (see [`Simulation::step`]). With `may_reject`, a step whose
    /// displacement would pass [`REJECT_GROWTH`] × `disp_max` is not taken: the start is
    /// restored (positions, orientations, strain, time, stretches; the neighbour list's
    /// displacements undone) and the shorter step to retry is returned.
    fn two_stage(
        &mut self,
        mut dt: f64,
        land_on: Option<f64>,
        tab: Tableau,
        may_reject: bool,
    ) -> Result<Option<f64>, SimError> {
        let implicit = self.config.implicit_springs;
        let x0 = self.positions.clone();
        let o0 = self.orientations.clone();
        let m0 = may_reject.then(|| self.memory.clone());
        let (g0, t0) = (self.strain, self.time);
        let u0 = self.state.velocity.clone();
        let r0 = self.state.rate;
        let first: Vec<FirstStage<S>> = self
            .state
            .contacts
            .iter()
            .map(|c| {
                let v = relative_velocity::<S>(c.n, c.ai, c.aj, &u0[c.i], &u0[c.j]) + c.affine * r0;
                FirstStage {
                    pair: (c.i, c.j),
                    stretch: if c.frictional { c.stretch } else { S::zero() },
                    sliding_velocity: c.tangential(v),
                }
            })
            .collect();
        // The first stage's springs were implicit over this fraction of the predicted step.
        let first_dashpot = self.state.spring_dt * STAGE_SPRING_FRACTION;
        // Aim at `land_on` with the first stage's rate; the end is adjusted below.
        let mut aimed = false;
        if let Some(target) = land_on {
            if r0 > 0.0 && g0 < target && g0 + r0 * dt >= target {
                dt = (target - g0) / r0;
                aimed = true;
            }
        }
        // Predictor: an Euler move to the second stage's point.
        let offset = tab.c * dt;
        let stage_strain = g0 + r0 * offset;
        self.euler_move(offset, stage_strain);
        let (dashpot, back) = if implicit {
            let d = STAGE_SPRING_FRACTION * dt;
            (d, d + tab.b1 / tab.b2 * first_dashpot)
        } else {
            (0.0, 0.0)
        };
        let cg_tolerance = self.config.cg_tolerance;
        self.evaluate(
            Some(SecondStage {
                step: dt,
                dashpot,
                back,
                velocity: &u0,
                rate: r0,
            }),
            cg_tolerance,
        )?;
        // Corrector: from the start, with the combined rate and velocities.
        let r1 = self.state.rate;
        let rate = tab.b1 * r0 + tab.b2 * r1;
        if let Some(m0) = m0 {
            let speed = u0
                .iter()
                .zip(&self.state.velocity)
                .map(|(a, b)| S::norm(a.v * tab.b1 + b.v * tab.b2))
                .fold(rate.abs(), f64::max);
            let limit = REJECT_GROWTH * self.config.disp_max_value();
            if speed * dt > limit {
                self.positions = x0;
                self.orientations = o0;
                self.memory = m0;
                self.strain = g0;
                self.time = t0;
                self.neighbors
                    .record(u0.iter().map(|g| S::to3(g.v * -offset)), stage_strain - g0);
                return Ok(Some(self.config.disp_max_value() / speed));
            }
        }
        let mut end_strain = g0 + rate * dt;
        if let Some(target) = land_on {
            // Land exactly: the combined rate differs from the first stage's by O(Δt), so the
            // step changes by a small fraction (never lengthened by more than a quarter).
            if rate > 0.0 && g0 < target {
                let need = (target - g0) / rate;
                if need <= dt || (aimed && need <= 1.25 * dt) {
                    dt = need;
                    end_strain = target;
                }
            }
        }
        let ly = self.box0.lengths()[1];
        let st = &self.state;
        let u1 = &st.velocity;
        // Stretches of the second stage's frictional contacts: from the start of the step by
        // the combined tangential velocities, each stage's in its own geometry (re-projected
        // and capped at the next evaluation). A contact that was not there at the start
        // takes the first stage's velocities in the second stage's geometry.
        self.memory.clear();
        for c in st.contacts.iter().filter(|c| c.frictional) {
            let (start, v0) = match first.binary_search_by(|f| f.pair.cmp(&(c.i, c.j))) {
                Ok(k) => (first[k].stretch, first[k].sliding_velocity),
                Err(_) => {
                    let v =
                        relative_velocity::<S>(c.n, c.ai, c.aj, &u0[c.i], &u0[c.j]) + c.affine * r0;
                    (S::zero(), c.tangential(v))
                }
            };
            let v1 = relative_velocity::<S>(c.n, c.ai, c.aj, &u1[c.i], &u1[c.j]) + c.affine * r1;
            self.memory.push(ContactMemory {
                i: c.i as u32,
                j: c.j as u32,
                stretch: start + (v0 * tab.b1 + c.tangential(v1) * tab.b2) * dt,
            });
        }
        self.strain = end_strain;
        let bx = self.sheared_box();
        let ex = S::ex();
        let vort = S::vorticity_unit();
        for k in 0..self.positions.len() {
            let x = x0[k];
            let y = S::comp(x, 1);
            // The second stage's point unwrapped (its image velocity is the one it had there).
            let y1 = y + offset * S::comp(u0[k].v, 1);
            let a0 = ex * (r0 * (y - 0.5 * ly)) + u0[k].v;
            let a1 = ex * (r1 * (y1 - 0.5 * ly)) + u1[k].v;
            let u = a0 * tab.b1 + a1 * tab.b2;
            let moved = S::to3(x + u * dt);
            self.positions[k] = S::from3(bx.wrap(moved).0);
            let w = (vort * r0 + u0[k].w) * tab.b1 + (vort * r1 + u1[k].w) * tab.b2;
            self.orientations[k] = S::rotate(o0[k], w, dt);
        }
        // The neighbour list already holds the predictor's displacement.
        self.neighbors.record(
            u0.iter()
                .zip(u1)
                .map(|(a, b)| S::to3(a.v * (tab.b1 * dt - offset) + b.v * (tab.b2 * dt))),
            end_strain - stage_strain,
        );
        self.time = t0 + dt;
        if implicit {
            self.spring_dt = self.next_spring_dt(dt);
        }
        self.step += 1;
        Ok(None)
    }

    /// The frame of the state last computed.
    pub fn frame(&self) -> Frame {
        let bx = self.sheared_box();
        let st = &self.state;
        let stress = match self.config.control() {
            Control::Stress(s) => s,
            Control::Rate(_) => st.stress[(0, 1)],
        };
        let mut interactions: Vec<Interaction> = st
            .contacts
            .iter()
            .map(|c| {
                let v =
                    relative_velocity::<S>(c.n, c.ai, c.aj, &st.velocity[c.i], &st.velocity[c.j])
                        + c.affine * st.rate;
                let fn_total = c.fn_spring - c.gamma_n * S::dot(c.n, v);
                Interaction {
                    i: c.i,
                    j: c.j,
                    kind: if c.frictional {
                        InteractionKind::Frictional
                    } else {
                        InteractionKind::Frictionless
                    },
                    sliding: c.sliding,
                    fn_total,
                    fn_spring: c.fn_spring,
                    ft: S::norm(c.ft_spring),
                    shift: c.shift,
                }
            })
            .collect();
        if !st.gaps.is_empty() {
            // Lubricating gaps carry no contact force; they are listed so that the frames
            // show the whole near-field network (the study's network uses frictional
            // contacts only).
            interactions.extend(st.gaps.iter().map(|g| Interaction {
                i: g.i,
                j: g.j,
                kind: InteractionKind::Lubrication,
                sliding: false,
                fn_total: 0.0,
                fn_spring: 0.0,
                ft: 0.0,
                shift: g.shift,
            }));
            interactions.sort_by_key(|it| (it.i, it.j));
        }
        Frame {
            dim: S::DIM,
            strain: self.strain,
            shear_offset: bx.shear_offset(),
            box_lengths: bx.lengths(),
            shear_rate: st.rate,
            stress,
            radii: self.radii.clone(),
            positions: self.positions.iter().map(|&p| S::to3(p)).collect(),
            interactions,
        }
    }

    /// Force and torque balance residual of the state last computed: the largest
    /// `|drag + springs + dashpots + lubrication|` over particles, each pair force recomputed
    /// pairwise (not through the solver's matrix).
    pub fn balance_residual(&self) -> f64 {
        self.balance_totals()
            .0
            .iter()
            .map(|g| g.dot(g).sqrt())
            .fold(0.0, f64::max)
    }

    /// The balance residual relative to the applied forces: `‖Σ forces‖ / ‖F‖` over all
    /// particles, with F the non-hydrodynamic forces plus the imposed flow's forces (the
    /// right-hand side of the solve, `F_C + γ̇ F_E`), each pair force recomputed pairwise.
    pub fn balance_residual_relative(&self) -> f64 {
        let (total, applied) = self.balance_totals();
        let norm = |v: &[Gen<S>]| v.iter().map(|g| g.dot(g)).sum::<f64>().sqrt();
        let f = norm(&applied);
        if f == 0.0 {
            norm(&total)
        } else {
            norm(&total) / f
        }
    }

    /// The balance residual per particle relative to the typical applied force: the largest
    /// `|Σ forces and torques|` over particles divided by the root-mean-square applied one
    /// (the right-hand side of the solve, `F_C + γ̇ F_E`, per particle), each pair force
    /// recomputed pairwise. 0 when nothing is applied and nothing is out of balance.
    pub fn balance_residual_per_particle(&self) -> f64 {
        let (total, applied) = self.balance_totals();
        let worst = total.iter().map(|g| g.dot(g).sqrt()).fold(0.0, f64::max);
        let n = applied.len().max(1) as f64;
        let typical = (applied.iter().map(|g| g.dot(g)).sum::<f64>() / n).sqrt();
        if typical == 0.0 {
            worst
        } else {
            worst / typical
        }
    }

    /// `(total force per particle, applied part of it)`.
    fn balance_totals(&self) -> (Vec<Gen<S>>, Vec<Gen<S>>) {
        let st = &self.state;
        if self.lubrication.is_some() {
            let n = self.len();
            let mut total = vec![Gen::<S>::zero(); n];
            let mut applied = vec![Gen::<S>::zero(); n];
            for (k, g) in total.iter_mut().enumerate() {
                let a = self.radii[k];
                g.v = -st.velocity[k].v * crate::hydro::drag_translation(a);
                g.w = -st.velocity[k].w * crate::hydro::drag_rotation(a);
            }
            for c in &st.contacts {
                c.scatter(c.spring_force(), &mut total);
                c.scatter(c.spring_force(), &mut applied);
            }
            let add = |out: &mut [Gen<S>], p: &TensorPair, f: [Vector3<f64>; 4]| {
                out[p.i].v += S::from3(f[0].into());
                out[p.i].w += S::ang_from3(f[1].into());
                out[p.j].v += S::from3(f[2].into());
                out[p.j].w += S::ang_from3(f[3].into());
            };
            for p in &st.tensor {
                let f = p.forces::<S>(&st.velocity[p.i], &st.velocity[p.j], st.rate);
                add(&mut total, p, f);
                add(&mut applied, p, p.rate_forces.map(|x| x * st.rate));
            }
            return (total, applied);
        }
        let mut total = vec![Gen::<S>::zero(); self.len()];
        for (k, g) in total.iter_mut().enumerate() {
            let a = self.radii[k];
            g.v = -st.velocity[k].v * crate::hydro::drag_translation(a);
            g.w = -st.velocity[k].w * crate::hydro::drag_rotation(a);
        }
        let mut applied = vec![Gen::<S>::zero(); self.len()];
        for c in &st.contacts {
            let v = relative_velocity::<S>(c.n, c.ai, c.aj, &st.velocity[c.i], &st.velocity[c.j])
                + c.affine * st.rate;
            c.scatter(c.spring_force() + c.dashpot_force(v), &mut total);
            c.scatter(
                c.spring_force() + c.dashpot_force(c.affine * st.rate),
                &mut applied,
            );
        }
        (total, applied)
    }
}
