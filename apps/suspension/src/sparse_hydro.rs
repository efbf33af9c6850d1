//! The velocity solve of the `normal` and `full` fidelity levels: one-body drag plus the
//! lubrication tensor blocks of every lubricating gap and contact dashpot, assembled into the
//! block-sparse matrix of [`crate::sparse_solve`] and solved behind [`ResistanceSolver`].
//!
//! Degrees of freedom ("model only what a scene requires"): a particle carries its
//! translations and, when the scene needs them, its rotations (2D: `U_x, U_y, Ω_z`; 3D:
//! `U, Ω`). Without friction and without shear-mode lubrication nothing exerts a torque and
//! nothing couples a rotation to anything else, so the rotations are left out of the matrix
//! (their disturbance is exactly zero); the system shrinks from 3N to 2N (2D) or 6N to 3N (3D).
//!
//! Linear solvers, chosen by [`SolverMethod`]: sparse Cholesky (the matrix is factorised
//! once per step and that factor serves both right-hand sides of the stress-control split;
//! the symbolic analysis is reused while the set of coupled pairs is unchanged);
//! block-Jacobi preconditioned conjugate gradients warm-started from the previous step;
//! conjugate gradients preconditioned by an earlier step's factor (`lagged`); conjugate
//! gradients preconditioned by the factor of this step's strong couplings (`sparsified`); and
//! `auto`, the default: Cholesky in 2D, `sparsified` in 3D, block-Jacobi CG for large 3D
//! systems.

use crate::error::SimError;
use crate::hydro::{HydroProblem, ResistanceSolver, SolveStats, TensorPair};
use crate::space::{Gen, Space};
use crate::sparse_solve::{FactorStats, PcgOptions, SolveInfo, SparseResistance};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Which linear solver the `normal`/`full` levels use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SolverMethod {
    /// The measured fastest for the system: `sparsified` in 3D up to [`AUTO_PCG_ABOVE_3D`]
    /// particles and `pcg` above (where the whole matrix's factor fills in), `cholesky` in 2D
    /// (where it stays cheap; see [`SolverMethod::resolve`]).
    Auto,
    /// Sparse Cholesky (faer, AMD ordering, symbolic reuse): one factorisation per step.
    Cholesky,
    /// Block-Jacobi preconditioned conjugate gradients (relative tolerance 10⁻¹²),
    /// warm-started from the previous step's velocities.
    Pcg,
    /// Sparse Cholesky refreshed only when it stops paying: in between, conjugate gradients
    /// preconditioned by the last factor (that of a nearby matrix) solve to 10⁻¹²,
    /// warm-started. The factor is refreshed when the last step's iterations cost more than
    /// the average step since the factor (factor included, at [`lag_factor_cost`]
    /// iterations), after [`LAG_MAX_AGE`] steps, and at every checkpoint (so that a resumed
    /// run repeats the uninterrupted one bit for bit).
    Lagged,
    /// Conjugate gradients (to 10⁻¹², warm-started) preconditioned by the factor of this
    /// step's matrix without its weak couplings ([`SPARSIFY_KEEP`]): a far sparser factor
    /// than the whole matrix's, redone every step.
    Sparsified,
}

/// Pair blocks whose largest entry is below this fraction of their particles' diagonal are
/// left out of the `sparsified` preconditioner. Measured (3D N = 500, φ = 0.56, σ̃ = 10, one
/// core, `examples/step_cost`): 0.1 leaves a factor of 0.43 M entries and 32 iterations a
/// solve (222 ms a midpoint step), 0.2 61 k and 49 (40 ms), 0.3 24 k and 55 (27 ms), 0.5 no
/// fill at all (the strong pairs form a forest) and 66 (30 ms), 1 126 iterations (48 ms);
/// the whole matrix's Cholesky factor, 1.4 M entries, 56 ms.
pub const SPARSIFY_KEEP: f64 = 0.3;

/// The strong part is thinned (its threshold doubled) until its factor holds at most this many
/// times its own entries: measured 1.1 at 3D N = 500, 1.4 at N = 2000, 7 at N = 5000, where
/// the factor of 2.5 M entries made a step 2.6× slower than block-Jacobi CG.
const SPARSIFY_MAX_FILL: f64 = 2.0;

/// The largest threshold the thinning goes to (where nearly only contacts are kept).
const SPARSIFY_KEEP_MAX: f64 = 2.4;

/// A `sparsified` solve still unconverged after this many iterations is redone directly.
const SPARSIFIED_GIVE_UP_ITERATIONS: usize = 400;

/// A factor is never used as preconditioner for more steps than this.
pub const LAG_MAX_AGE: usize = 200;

/// The cost of a factorisation in preconditioned iterations (both right-hand sides), as
/// measured (`examples/step_cost`): ≈ 7 for the 2D monolayer, ≈ 11 for 3D with rotations.
/// A fixed number rather than a timing keeps the refresh decisions, and so the run,
/// reproducible.
pub fn lag_factor_cost(dofs_per_particle: usize) -> f64 {
    if dofs_per_particle >= 6 {
        11.0
    } else {
        7.0
    }
}
/// A lagged solve still unconverged after this many iterations is redone directly.
const LAG_GIVE_UP_ITERATIONS: usize = 50;

impl SolverMethod {
    /// Name as written in configs.
    pub fn as_str(&self) -> &'static str {
        match self {
            SolverMethod::Auto => "auto",
            SolverMethod::Cholesky => "cholesky",
            SolverMethod::Pcg => "pcg",
            SolverMethod::Lagged => "lagged",
            SolverMethod::Sparsified => "sparsified",
        }
    }

    /// The method `Auto` stands for with `particles` particles in `dim` dimensions (any other
    /// method stands for itself). Measured per midpoint step, one core (`examples/step_cost`,
    /// φ = 0.56 / φ_A = 0.78, `full`, σ̃ = 10 unless said): 3D N = 500 `sparsified` 27 ms
    /// against `cholesky` 56 ms (σ̃ = 1: 27 against 58); 3D N = 2000 `sparsified` 176 against
    /// `pcg` 202; 2D N = 2000 `cholesky` 22 against `sparsified` 35; and per Euler step 3D
    /// N = 5000 `pcg` 337 against `sparsified` 399.
    pub fn resolve(self, dim: usize, particles: usize) -> SolverMethod {
        match self {
            SolverMethod::Auto if dim == 3 && particles > AUTO_PCG_ABOVE_3D => SolverMethod::Pcg,
            SolverMethod::Auto if dim == 3 => SolverMethod::Sparsified,
            SolverMethod::Auto => SolverMethod::Cholesky,
            m => m,
        }
    }

    /// Parses a config name.
    pub fn parse(name: &str) -> Option<Self> {
        [
            Self::Auto,
            Self::Cholesky,
            Self::Pcg,
            Self::Lagged,
            Self::Sparsified,
        ]
        .into_iter()
        .find(|m| m.as_str() == name)
    }
}

/// Above this many particles a 3D system is solved by `pcg` under `auto`, `sparsified` below:
/// where the two measured ratios (0.87 at N = 2000, 1.18 at 5000; [`SolverMethod::resolve`])
/// cross, interpolated in log N.
pub const AUTO_PCG_ABOVE_3D: usize = 3000;

/// Where the lagged method stands with its factor.
#[derive(Clone, Copy, Debug, Default)]
struct Lag {
    /// Factor at the next prepare.
    refresh: bool,
    /// The current matrix was factorised in this step's prepare: solve directly.
    factored_now: bool,
    /// Steps since the factor was computed.
    age: usize,
    /// Iterations spent since the factor was computed.
    spent: usize,
}

/// Sparse solver of the lubricated resistance problem (see the module docs).
pub struct SparseSolver<S: Space> {
    method: SolverMethod,
    rotations: bool,
    /// Which of the six 3D dofs `[U_x, U_y, U_z, Ω_x, Ω_y, Ω_z]` a particle carries.
    sel: Vec<usize>,
    matrix: Option<SparseResistance>,
    /// The `sparsified` method's preconditioner matrix and factor.
    strong: Option<SparseResistance>,
    radii: Vec<f64>,
    pairs: Vec<TensorPair>,
    /// Strain rate per unit γ̇ of `u∞ = γ̇ y x̂`.
    strain_unit: Matrix3<f64>,
    flat: Vec<f64>,
    flat2: Vec<f64>,
    block: Vec<f64>,
    /// Conjugate-gradient stopping rule (the PCG method; the tolerance and, capped by their
    /// give-up counts, the iterations of `lagged` and `sparsified` too).
    pub pcg: PcgOptions,
    lag: Lag,
    _space: std::marker::PhantomData<S>,
}

impl<S: Space> SparseSolver<S> {
    /// A solver with the given method; `rotations` says whether the particles' rotations
    /// are unknowns of the solve.
    pub fn new(method: SolverMethod, rotations: bool) -> Self {
        // `Auto` needs the system size; callers resolve it (an unresolved one means a small
        // system).
        let method = method.resolve(S::DIM, 0);
        let sel: Vec<usize> = match (S::DIM, rotations) {
            (2, true) => vec![0, 1, 5],
            (2, false) => vec![0, 1],
            (_, true) => (0..6).collect(),
            (_, false) => vec![0, 1, 2],
        };
        let mut strain_unit = Matrix3::zeros();
        strain_unit[(0, 1)] = 0.5;
        strain_unit[(1, 0)] = 0.5;
        SparseSolver {
            method,
            rotations,
            sel,
            matrix: None,
            strong: None,
            radii: Vec::new(),
            pairs: Vec::new(),
            strain_unit,
            flat: Vec::new(),
            flat2: Vec::new(),
            block: Vec::new(),
            pcg: PcgOptions {
                tolerance: 1e-12,
                max_iterations: 20_000,
            },
            // No factor yet: the first prepare factorises.
            lag: Lag::default(),
            _space: std::marker::PhantomData,
        }
    }

    /// The same solver with its conjugate-gradient solves stopping at `tolerance` (relative
    /// residual) instead of 10⁻¹².
    pub fn with_cg_tolerance(mut self, tolerance: f64) -> Self {
        self.pcg.tolerance = tolerance;
        self
    }

    /// Whether rotations are unknowns of the solve.
    pub fn rotations(&self) -> bool {
        self.rotations
    }

    /// Dofs per particle of the assembled system.
    pub fn dofs_per_particle(&self) -> usize {
        self.sel.len()
    }

    /// Counters of the Cholesky path (symbolic analyses, factorisations, fill).
    pub fn factor_stats(&self) -> FactorStats {
        self.strong
            .as_ref()
            .or(self.matrix.as_ref())
            .map(|m| m.stats())
            .unwrap_or_default()
    }

    /// The assembled matrix of the last [`ResistanceSolver::prepare`] (tests, diagnostics).
    pub fn matrix(&self) -> Option<&SparseResistance> {
        self.matrix.as_ref()
    }

    fn flatten(&self, q: &[Gen<S>], out: &mut Vec<f64>) {
        out.clear();
        self.append_flat(q, out);
    }

    /// Appends the solved-for components of `q` to `out` (the layout of the right-hand sides).
    fn append_flat(&self, q: &[Gen<S>], out: &mut Vec<f64>) {
        for g in q {
            let v = S::to3(g.v);
            let w = S::ang_to3(g.w);
            for &s in &self.sel {
                out.push(if s < 3 { v[s] } else { w[s - 3] });
            }
        }
    }

    fn unflatten(&self, x: &[f64], q: &mut [Gen<S>]) {
        let d = self.sel.len();
        for (k, g) in q.iter_mut().enumerate() {
            let mut v = [0.0; 3];
            let mut w = [0.0; 3];
            for (c, &s) in self.sel.iter().enumerate() {
                if s < 3 {
                    v[s] = x[k * d + c];
                } else {
                    w[s - 3] = x[k * d + c];
                }
            }
            g.v = S::from3(v);
            g.w = S::ang_from3(w);
        }
    }

    fn check_len(&self, what: &str, len: usize) -> Result<(), SimError> {
        if len != self.radii.len() {
            return Err(SimError::Solve(format!(
                "{what} has {len} entries, the solver was prepared for {} particles",
                self.radii.len()
            )));
        }
        Ok(())
    }

    fn solve_flat(&mut self, nrhs: usize, guesses: &[&[Gen<S>]]) -> Result<SolveStats, SimError> {
        // Guesses flattened with the layout of the right-hand sides (iterative methods only).
        let mut x = Vec::new();
        if self.method != SolverMethod::Cholesky {
            for guess in guesses.iter().take(nrhs) {
                self.append_flat(guess, &mut x);
            }
        }
        let m = self
            .matrix
            .as_mut()
            .ok_or_else(|| SimError::Solve("solve before prepare".into()))?;
        let nd = m.dofs();
        match self.method {
            SolverMethod::Cholesky | SolverMethod::Auto => {
                m.solve_multi(&mut self.flat, nrhs)
                    .map_err(|e| SimError::Solve(e.to_string()))?;
                Ok(SolveStats {
                    iterations: 1,
                    residual: 0.0,
                })
            }
            SolverMethod::Lagged => {
                let direct = |m: &mut SparseResistance, flat: &mut [f64]| {
                    m.solve_multi(flat, nrhs)
                        .map_err(|e| SimError::Solve(e.to_string()))
                };
                if self.lag.factored_now {
                    self.lag.factored_now = false;
                    direct(m, &mut self.flat)?;
                    return Ok(SolveStats::default());
                }
                let opts = PcgOptions {
                    tolerance: self.pcg.tolerance,
                    max_iterations: LAG_GIVE_UP_ITERATIONS,
                };
                self.lag.age += 1;
                match m.pcg_with_factor(&self.flat, &mut x, nrhs, &opts) {
                    Ok(info) => {
                        // Renew when this step cost more than the average step of the cycle
                        // so far (the factor spread over it): the cycle's average cost is
                        // then at its minimum.
                        self.lag.spent += info.iterations;
                        let average = (lag_factor_cost(self.sel.len()) + self.lag.spent as f64)
                            / self.lag.age as f64;
                        if info.iterations as f64 > average || self.lag.age >= LAG_MAX_AGE {
                            self.lag.refresh = true;
                        }
                        self.flat = x;
                        Ok(info.into())
                    }
                    Err(_) => {
                        // The old factor no longer serves (or CG broke down).
                        factor_and_solve(m, &mut self.flat, nrhs)?;
                        self.lag = Lag::default();
                        Ok(SolveStats {
                            iterations: LAG_GIVE_UP_ITERATIONS,
                            residual: 0.0,
                        })
                    }
                }
            }
            SolverMethod::Sparsified => {
                let strong = self
                    .strong
                    .as_mut()
                    .ok_or_else(|| SimError::Solve("solve before prepare".into()))?;
                let opts = PcgOptions {
                    tolerance: self.pcg.tolerance,
                    max_iterations: self.pcg.max_iterations.min(SPARSIFIED_GIVE_UP_ITERATIONS),
                };
                match m.pcg_preconditioned_by(strong, &self.flat, &mut x, nrhs, &opts) {
                    Ok(info) => {
                        self.flat = x;
                        Ok(info.into())
                    }
                    Err(_) => {
                        // The weak couplings matter too much here (or CG broke down).
                        factor_and_solve(m, &mut self.flat, nrhs)?;
                        Ok(SolveStats {
                            iterations: SPARSIFIED_GIVE_UP_ITERATIONS,
                            residual: 0.0,
                        })
                    }
                }
            }
            SolverMethod::Pcg => {
                let mut stats = SolveStats::default();
                for c in 0..nrhs {
                    let cols = c * nd..(c + 1) * nd;
                    let info = m
                        .pcg(&self.flat[cols.clone()], &mut x[cols], &self.pcg)
                        .map_err(|e| SimError::Solve(e.to_string()))?;
                    stats.iterations += info.iterations;
                    stats.residual = stats.residual.max(info.residual);
                }
                self.flat = x;
                Ok(stats)
            }
        }
    }
}

impl From<SolveInfo> for SolveStats {
    fn from(info: SolveInfo) -> Self {
        SolveStats {
            iterations: info.iterations,
            residual: info.residual,
        }
    }
}

/// The fallback of the iterative methods: factorise the whole matrix and solve directly.
fn factor_and_solve(
    m: &mut SparseResistance,
    flat: &mut [f64],
    nrhs: usize,
) -> Result<(), SimError> {
    let err = |e: crate::sparse_solve::SolveError| SimError::Solve(e.to_string());
    m.factor().map_err(err)?;
    m.solve_multi(flat, nrhs).map_err(err)
}

impl<S: Space> ResistanceSolver<S> for SparseSolver<S> {
    fn name(&self) -> &'static str {
        match self.method {
            SolverMethod::Cholesky | SolverMethod::Auto => "sparse-cholesky",
            SolverMethod::Pcg => "sparse-pcg",
            SolverMethod::Lagged => "sparse-lagged-cholesky",
            SolverMethod::Sparsified => "sparse-sparsified-cg",
        }
    }

    fn prepare(&mut self, problem: &HydroProblem<S>) -> Result<(), SimError> {
        let n = problem.radii.len();
        if !problem.pairs.is_empty() {
            return Err(SimError::Solve(
                "the sparse solver takes lubrication tensor pairs, not B^T D B dashpots".into(),
            ));
        }
        let d = self.sel.len();
        let err = |e: crate::sparse_solve::SolveError| SimError::Solve(e.to_string());
        let rebuild = !matches!(&self.matrix, Some(m) if m.particles() == n);
        if rebuild {
            self.matrix = Some(SparseResistance::new(n, d).map_err(err)?);
        }
        self.radii.clear();
        self.radii.extend_from_slice(problem.radii);
        self.pairs.clear();
        self.pairs.extend_from_slice(problem.tensor_pairs);
        let sel = &self.sel;
        let m = self.matrix.as_mut().expect("matrix was just built");
        m.clear();
        let mut diag = [0.0; 6];
        for (i, &a) in problem.radii.iter().enumerate() {
            for (c, &s) in sel.iter().enumerate() {
                diag[c] = if s < 3 {
                    crate::hydro::drag_translation(a)
                } else {
                    crate::hydro::drag_rotation(a)
                };
            }
            m.add_diagonal_entries(i, &diag[..d]).map_err(err)?;
        }
        let w = 2 * d;
        self.block.resize(w * w, 0.0);
        for p in problem.tensor_pairs {
            if p.i >= n || p.j >= n || p.i == p.j {
                return Err(SimError::Solve(format!(
                    "pair ({}, {}) invalid for {n} particles",
                    p.i, p.j
                )));
            }
            // The pair's 6×6 blocks (3D dofs `U, Ω`), restricted to the solved dofs.
            for a in 0..2 {
                for b in 0..2 {
                    let full = p.resistance.block(a, b);
                    for (ri, &s) in sel.iter().enumerate() {
                        for (ci, &t) in sel.iter().enumerate() {
                            self.block[(a * d + ri) * w + b * d + ci] = full[(s, t)];
                        }
                    }
                }
            }
            m.add_pair_block(p.i, p.j, &self.block).map_err(err)?;
        }
        match self.method {
            SolverMethod::Cholesky | SolverMethod::Auto => {
                m.factor().map_err(err)?;
            }
            SolverMethod::Sparsified => {
                let strong = self
                    .strong
                    .get_or_insert_with(|| SparseResistance::new(n, d).expect("valid shape"));
                // Where the strong pairs percolate into a 3D network (large systems), the
                // factor fills in as the whole matrix's does: drop more until it does not.
                let mut keep = SPARSIFY_KEEP;
                loop {
                    m.strong_part_into(keep, strong);
                    if keep >= SPARSIFY_KEEP_MAX
                        || strong.fill_ratio().map_err(err)? <= SPARSIFY_MAX_FILL
                    {
                        break;
                    }
                    keep *= 2.0;
                }
                strong.factor().map_err(err)?;
            }
            SolverMethod::Lagged if self.lag.refresh || !m.has_factor() => {
                m.factor().map_err(err)?;
                self.lag = Lag {
                    factored_now: true,
                    ..Lag::default()
                };
            }
            _ => {}
        }
        Ok(())
    }

    fn set_cg_tolerance(&mut self, tolerance: f64) {
        self.pcg.tolerance = tolerance;
    }

    fn restart(&mut self) {
        self.lag.refresh = true;
    }

    fn apply(&self, q: &[Gen<S>], out: &mut [Gen<S>]) {
        let Some(m) = &self.matrix else {
            return;
        };
        let mut x = Vec::new();
        self.flatten(q, &mut x);
        let mut y = vec![0.0; x.len()];
        if m.apply(&x, &mut y).is_ok() {
            self.unflatten(&y, out);
        }
    }

    fn add_rate_forces(&self, out: &mut [Gen<S>]) {
        for p in &self.pairs {
            let f = &p.rate_forces;
            out[p.i].v += S::from3(f[0].into());
            out[p.j].v += S::from3(f[2].into());
            if self.rotations {
                out[p.i].w += S::ang_from3(f[1].into());
                out[p.j].w += S::ang_from3(f[3].into());
            }
        }
    }

    fn solve(&mut self, rhs: &[Gen<S>], q: &mut [Gen<S>]) -> Result<SolveStats, SimError> {
        self.check_len("right-hand side", rhs.len())?;
        self.check_len("solution", q.len())?;
        let mut flat = std::mem::take(&mut self.flat);
        self.flatten(rhs, &mut flat);
        self.flat = flat;
        let guess: Vec<Gen<S>> = q.to_vec();
        let st = self.solve_flat(1, &[&guess])?;
        let flat = std::mem::take(&mut self.flat);
        self.unflatten(&flat, q);
        self.flat = flat;
        Ok(st)
    }

    fn solve_both(
        &mut self,
        rhs0: &[Gen<S>],
        q0: &mut [Gen<S>],
        rhs1: &[Gen<S>],
        q1: &mut [Gen<S>],
    ) -> Result<(SolveStats, SolveStats), SimError> {
        for (w, l) in [
            ("right-hand side 0", rhs0.len()),
            ("right-hand side 1", rhs1.len()),
            ("solution 0", q0.len()),
            ("solution 1", q1.len()),
        ] {
            self.check_len(w, l)?;
        }
        let mut flat = std::mem::take(&mut self.flat);
        let mut second = std::mem::take(&mut self.flat2);
        self.flatten(rhs0, &mut flat);
        self.flatten(rhs1, &mut second);
        flat.extend_from_slice(&second);
        self.flat = flat;
        let st = self.solve_flat(2, &[q0, q1])?;
        let nd = self.sel.len() * self.radii.len();
        let flat = std::mem::take(&mut self.flat);
        self.unflatten(&flat[..nd], q0);
        self.unflatten(&flat[nd..], q1);
        self.flat = flat;
        self.flat2 = second;
        // The work is shared: report it all on the first right-hand side.
        Ok((st, SolveStats::default()))
    }

    fn factor_stats(&self) -> Option<FactorStats> {
        Some(SparseSolver::factor_stats(self))
    }

    fn stresslet_sum(&self, q: &[Gen<S>], rate: f64) -> Matrix3<f64> {
        let mut s = Matrix3::zeros();
        let strain = self.strain_unit * rate;
        let v = |x: S::Vector| Vector3::from(S::to3(x));
        let w = |x: S::Ang| Vector3::from(S::ang_to3(x));
        for p in &self.pairs {
            if let Some(st) = &p.stresslet {
                let (qi, qj) = (&q[p.i], &q[p.j]);
                let pair = st.stresslets(&v(qi.v), &w(qi.w), &v(qj.v), &w(qj.w), &strain);
                s += pair[0] + pair[1];
            }
        }
        s
    }
}
