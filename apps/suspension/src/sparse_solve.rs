//! The global resistance matrix `R_FU` as a block-sparse symmetric matrix, and its solve.
//!
//! `R_FU` = one-body Stokes drag on the diagonal + Σ pair blocks (lubrication, contact
//! dashpots). It is stored as `d × d` blocks (`d` = 3 dofs per particle in 2D: `U_x, U_y, Ω_z`;
//! 6 in 3D: `U, Ω`): one diagonal block per particle and one upper block per coupled pair.
//!
//! Two solvers sit behind [`SparseResistance::solve_with`]:
//! * [`Method::Cholesky`] (default): faer's sparse `LLᵀ` on the upper triangle in CSC form with
//!   an AMD fill-reducing ordering. The symbolic factorisation is kept and reused for as long as
//!   the set of coupled pairs (the sparsity pattern) is unchanged; pairs registered with
//!   [`SparseResistance::add_pair_pattern`] but carrying no values keep a superset pattern
//!   (a Verlet-skin neighbour list) so that the analysis is redone only when that list changes.
//!   One numeric factorisation serves any number of right-hand sides
//!   ([`SparseResistance::solve_multi`]: the two of the stress-control split at once).
//! * [`Method::Pcg`]: conjugate gradients preconditioned by the inverse diagonal blocks,
//!   warm-started from the initial `x`; no factorisation, for large systems.
//!
//! Assembly: [`SparseResistance::clear`], then [`SparseResistance::add_drag`] /
//! [`SparseResistance::add_diagonal`] and [`SparseResistance::add_pair_block`] /
//! [`SparseResistance::add_pair`] (repeated pairs accumulate), then
//! [`SparseResistance::factor`] and [`SparseResistance::solve`].

use crate::lubrication::PairResistance;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use nalgebra::DMatrix;

/// What went wrong in assembly or solve.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SolveError {
    /// A particle index beyond the matrix.
    #[error("particle index {index} out of range for {particles} particles")]
    OutOfRange {
        /// The offending index.
        index: usize,
        /// Number of particles of the matrix.
        particles: usize,
    },
    /// A pair block with `i == j` (self-coupling belongs on the diagonal).
    #[error("pair ({index}, {index}) couples a particle with itself; use add_diagonal")]
    SelfPair {
        /// The particle.
        index: usize,
    },
    /// A block or vector of the wrong length.
    #[error("{what} has {got} entries, expected {expected}")]
    Size {
        /// Which argument.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length it must have.
        expected: usize,
    },
    /// Unsupported dofs per particle.
    #[error(
        "dofs per particle must be 2 (2D, translations only), 3 (2D, or 3D translations \
         only) or 6 (3D), got {0}"
    )]
    Dofs(usize),
    /// A NaN or infinity in the assembled matrix.
    #[error("non-finite entry in the resistance matrix (block of particle {particle})")]
    NonFinite {
        /// A particle whose row holds it.
        particle: usize,
    },
    /// Cholesky met a non-positive pivot.
    #[error(
        "resistance matrix is not positive definite (non-positive pivot at dof {dof}, \
         particle {particle})"
    )]
    NotPositiveDefinite {
        /// Global dof index of the pivot.
        dof: usize,
        /// Its particle.
        particle: usize,
    },
    /// `solve` without a valid factorisation of the current values.
    #[error("the matrix has no factorisation of its current values: call factor() first")]
    NotFactored,
    /// PCG did not reach the tolerance.
    #[error(
        "conjugate gradients did not converge in {iterations} iterations \
         (relative residual {residual:.3e})"
    )]
    NoConvergence {
        /// Iterations done.
        iterations: usize,
        /// Relative residual reached.
        residual: f64,
    },
    /// An error reported by faer (allocation, index overflow).
    #[error("sparse factorisation failed: {0}")]
    Backend(String),
}

/// faer goes supernodal when the factorisation's flops per factor entry exceed 40 times this.
/// At 0.25 (10 flops per entry) the strong part of a 3D N = 500 or 2000 system (a few flops
/// per entry) is factorised column by column (3D N = 500: 27 ms a midpoint step against 42
/// in supernodes, whose dense kernels do not pay at that size), while a strong part that
/// fills in (3D N = 5000 before it is thinned: 2.5 M entries) goes supernodal.
const LITTLE_FILL_SUPERNODAL_THRESHOLD: SupernodalThreshold = SupernodalThreshold(0.25);

/// Which linear solver [`SparseResistance::solve_with`] uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Sparse Cholesky (factorises when the values changed since the last factorisation).
    Cholesky,
    /// Block-Jacobi preconditioned conjugate gradients, warm-started from `x`.
    Pcg(PcgOptions),
}

/// Stopping rule of the conjugate-gradient solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PcgOptions {
    /// Stop when `|b − R x| ≤ tolerance · |b|`.
    pub tolerance: f64,
    /// Give up (an error) after this many iterations.
    pub max_iterations: usize,
}

impl Default for PcgOptions {
    fn default() -> Self {
        PcgOptions {
            tolerance: 1e-10,
            max_iterations: 10_000,
        }
    }
}

/// Cost and outcome of one solve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveInfo {
    /// CG iterations (0 for a direct solve).
    pub iterations: usize,
    /// Relative residual `|b − R x| / |b|` (computed for CG; 0 when not measured).
    pub residual: f64,
}

/// Counters of the Cholesky path (to check pattern reuse and to report costs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FactorStats {
    /// Symbolic analyses done so far.
    pub symbolic: usize,
    /// Wall seconds spent in them (ordering + symbolic factorisation), to weigh them against
    /// the numeric work as the pattern changes more often in larger systems.
    pub symbolic_seconds: f64,
    /// Numeric factorisations done so far.
    pub numeric: usize,
    /// Whether the last `factor()` reused the previous symbolic analysis.
    pub reused_symbolic: bool,
    /// Stored entries of the upper triangle of `R`.
    pub nnz_matrix: usize,
    /// Stored entries of the factor.
    pub nnz_factor: usize,
    /// Whether faer chose its supernodal (dense-block) factorisation.
    pub supernodal: bool,
}

#[derive(Clone, Copy, Debug)]
struct OffBlock {
    lo: u32,
    hi: u32,
    /// Offset of the d×d row-major block `R[lo dofs, hi dofs]` in `off`, or `usize::MAX` for a
    /// pattern-only (structurally zero) pair.
    start: usize,
}

struct CholeskyCache {
    /// Deduplicated pattern keys `(hi, lo)` sorted, for which `symbolic` was computed.
    keys: Vec<(u32, u32)>,
    /// Block-column pointers into `keys` (length n + 1).
    block_col: Vec<usize>,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    mem: MemBuffer,
    /// Whether `l_values` factorises the current matrix values.
    valid: bool,
    /// A column-by-column factor regrouped into d×d blocks, for faster preconditioning.
    blocked: Option<BlockFactor>,
}

impl CholeskyCache {
    /// `z ← L⁻ᵀ L⁻¹ z` for `nrhs ≤ 2` columns of length `nd`.
    fn precondition(&mut self, z: &mut [f64], nd: usize, nrhs: usize) {
        if let Some(b) = &mut self.blocked {
            for col in z.chunks_exact_mut(nd).take(nrhs) {
                b.solve(col);
            }
            return;
        }
        let llt = LltRef::new(&self.symbolic, &self.l_values);
        let m = MatMut::from_column_major_slice_mut(z, nd, nrhs);
        llt.solve_in_place_with_conj(Conj::No, m, Par::Seq, MemStack::new(&mut self.mem));
    }
}

/// A Cholesky factor `P R Pᵀ = L Lᵀ` whose permutation keeps each particle's `d` dofs together,
/// stored as d×d blocks: a lower-triangular block per particle and the dense blocks below it.
/// Its triangular solves run block by block with the block size a constant, where the
/// column-by-column solve spends its time on one index per entry; it serves the strong part of
/// [`SparseResistance::strong_part_into`], whose factor is applied at every CG iteration.
struct BlockFactor {
    d: usize,
    /// New dof `k` holds old dof `fwd[k]`.
    fwd: Vec<usize>,
    /// Per particle (new order), the inverse of its d×d lower-triangular diagonal block,
    /// row-major: the solves multiply by it (independent rows) instead of substituting (a
    /// chain of dependent divisions).
    diag: Vec<f64>,
    /// Per particle `J`, its blocks below the diagonal: `start[J]..start[J + 1]`.
    start: Vec<usize>,
    /// Each block's particle row `I > J`.
    rows: Vec<u32>,
    /// Each block, row-major: entry `(r, c)` is `L[I d + r, J d + c]`.
    blocks: Vec<f64>,
    /// The permuted right-hand side.
    y: Vec<f64>,
}

impl BlockFactor {
    /// From a column-by-column lower factor (CSC, rows sorted) of the permuted matrix;
    /// `None` where the permutation splits a particle's dofs, an entry lies above the diagonal
    /// or a diagonal block is singular (not a factor this can regroup).
    fn from_columns(
        d: usize,
        col_ptr: &[usize],
        row_idx: &[usize],
        values: &[f64],
        fwd: &[usize],
    ) -> Option<BlockFactor> {
        let nd = fwd.len();
        // The block sizes `solve` is compiled for.
        if !matches!(d, 2 | 3 | 6) || !nd.is_multiple_of(d) || col_ptr.len() != nd + 1 {
            return None;
        }
        let n = nd / d;
        if (0..nd).any(|k| fwd[k] / d != fwd[k - k % d] / d) {
            return None;
        }
        let dd = d * d;
        let mut f = BlockFactor {
            d,
            fwd: fwd.to_vec(),
            diag: vec![0.0; n * dd],
            start: Vec::with_capacity(n + 1),
            rows: Vec::new(),
            blocks: Vec::new(),
            y: vec![0.0; nd],
        };
        let mut slot = vec![usize::MAX; n];
        f.start.push(0);
        for j in 0..n {
            let first = f.rows.len();
            for c in 0..d {
                let col = j * d + c;
                for p in col_ptr[col]..col_ptr[col + 1] {
                    let (row, v) = (row_idx[p], values[p]);
                    let (i, r) = (row / d, row % d);
                    if i < j || (i == j && r < c) {
                        return None;
                    }
                    if i == j {
                        f.diag[j * dd + r * d + c] = v;
                        continue;
                    }
                    if slot[i] == usize::MAX {
                        slot[i] = f.rows.len();
                        f.rows.push(i as u32);
                        f.blocks.resize(f.blocks.len() + dd, 0.0);
                    }
                    f.blocks[slot[i] * dd + r * d + c] = v;
                }
            }
            for &i in &f.rows[first..] {
                slot[i as usize] = usize::MAX;
            }
            invert_lower(&mut f.diag[j * dd..(j + 1) * dd], d)?;
            f.start.push(f.rows.len());
        }
        Some(f)
    }

    /// `z ← Pᵀ L⁻ᵀ L⁻¹ P z` for one column.
    fn solve(&mut self, z: &mut [f64]) {
        match self.d {
            2 => self.solve_blocks::<2>(z),
            3 => self.solve_blocks::<3>(z),
            6 => self.solve_blocks::<6>(z),
            d => unreachable!("block size {d}: from_columns builds only 2, 3 and 6"),
        }
    }

    fn solve_blocks<const D: usize>(&mut self, z: &mut [f64]) {
        let dd = D * D;
        let n = self.start.len() - 1;
        let y = &mut self.y;
        for (yk, &old) in y.iter_mut().zip(&self.fwd) {
            *yk = z[old];
        }
        // L y' = y, particle by particle.
        for j in 0..n {
            let inv = &self.diag[j * dd..(j + 1) * dd];
            let t: [f64; D] = y[j * D..(j + 1) * D].try_into().expect("D entries");
            let mut yj = [0.0; D];
            for r in 0..D {
                for c in 0..=r {
                    yj[r] += inv[r * D + c] * t[c];
                }
            }
            y[j * D..(j + 1) * D].copy_from_slice(&yj);
            for s in self.start[j]..self.start[j + 1] {
                let i = self.rows[s] as usize * D;
                let b = &self.blocks[s * dd..(s + 1) * dd];
                for r in 0..D {
                    let mut t = 0.0;
                    for c in 0..D {
                        t += b[r * D + c] * yj[c];
                    }
                    y[i + r] -= t;
                }
            }
        }
        // Lᵀ y'' = y', in reverse.
        for j in (0..n).rev() {
            let mut yj: [f64; D] = y[j * D..(j + 1) * D].try_into().expect("D entries");
            for s in self.start[j]..self.start[j + 1] {
                let i = self.rows[s] as usize * D;
                let b = &self.blocks[s * dd..(s + 1) * dd];
                for r in 0..D {
                    let yi = y[i + r];
                    for c in 0..D {
                        yj[c] -= b[r * D + c] * yi;
                    }
                }
            }
            let inv = &self.diag[j * dd..(j + 1) * dd];
            let mut out = [0.0; D];
            for r in 0..D {
                for c in 0..=r {
                    out[c] += inv[r * D + c] * yj[r];
                }
            }
            y[j * D..(j + 1) * D].copy_from_slice(&out);
        }
        for (yk, &old) in y.iter().zip(&self.fwd) {
            z[old] = *yk;
        }
    }
}

/// Inverts in place the lower-triangular `d×d` row-major block `l`, `d ≤ 6` (its upper
/// triangle is zero on entry and stays so); `None` for a zero or non-finite pivot.
fn invert_lower(l: &mut [f64], d: usize) -> Option<()> {
    let mut inv = [0.0; 36];
    for c in 0..d {
        // Column c of the inverse: L x = e_c, by substitution from row c down.
        for r in c..d {
            let mut t = if r == c { 1.0 } else { 0.0 };
            for k in c..r {
                t -= l[r * d + k] * inv[k * d + c];
            }
            let pivot = l[r * d + r];
            if pivot == 0.0 || !pivot.is_finite() {
                return None;
            }
            inv[r * d + c] = t / pivot;
        }
    }
    l.copy_from_slice(&inv[..d * d]);
    Some(())
}

/// Preconditioned conjugate gradients for `nrhs` right-hand sides (columns of length `nd` in
/// `b`; guesses in `x` on entry, solutions on return). The columns advance in lockstep so that
/// one multi-column `precondition` call serves them all. Stops when `|b − A x| ≤ tolerance ·
/// |b|` for every column; the iterations reported are those of the slowest column.
fn block_cg(
    nd: usize,
    nrhs: usize,
    b: &[f64],
    x: &mut [f64],
    opts: &PcgOptions,
    apply: impl Fn(&[f64], &mut [f64]) -> Result<(), SolveError>,
    mut precondition: impl FnMut(&mut [f64]),
) -> Result<SolveInfo, SolveError> {
    for (what, len) in [("b", b.len()), ("x", x.len())] {
        if len != nd * nrhs {
            return Err(SolveError::Size {
                what,
                got: len,
                expected: nd * nrhs,
            });
        }
    }
    let dot = |u: &[f64], v: &[f64]| -> f64 { u.iter().zip(v).map(|(a, b)| a * b).sum() };
    let col = |k: usize| k * nd..(k + 1) * nd;
    let bb: Vec<f64> = (0..nrhs).map(|k| dot(&b[col(k)], &b[col(k)])).collect();
    let mut target = vec![0.0; nrhs];
    for k in 0..nrhs {
        if !bb[k].is_finite() {
            return Err(SolveError::NonFinite { particle: 0 });
        }
        target[k] = opts.tolerance * opts.tolerance * bb[k];
        // A zero right-hand side has the zero solution; a non-finite guess is dropped.
        if bb[k] == 0.0 || !x[col(k)].iter().all(|v| v.is_finite()) {
            x[col(k)].iter_mut().for_each(|v| *v = 0.0);
        }
    }
    let relative = |rr: f64, k: usize| {
        if bb[k] > 0.0 {
            (rr / bb[k]).sqrt()
        } else {
            0.0
        }
    };
    let mut r = vec![0.0; nd * nrhs];
    let mut ap = vec![0.0; nd];
    for k in 0..nrhs {
        apply(&x[col(k)], &mut ap)?;
        for (i, ri) in r[col(k)].iter_mut().enumerate() {
            *ri = b[k * nd + i] - ap[i];
        }
    }
    let mut rr: Vec<f64> = (0..nrhs).map(|k| dot(&r[col(k)], &r[col(k)])).collect();
    let mut z = r.clone();
    precondition(&mut z);
    let mut p = z.clone();
    let mut rz: Vec<f64> = (0..nrhs).map(|k| dot(&r[col(k)], &z[col(k)])).collect();
    let mut it = 0;
    loop {
        let active: Vec<usize> = (0..nrhs).filter(|&k| rr[k] > target[k]).collect();
        if active.is_empty() {
            break;
        }
        if it >= opts.max_iterations {
            let worst = active
                .iter()
                .map(|&k| relative(rr[k], k))
                .fold(0.0, f64::max);
            return Err(SolveError::NoConvergence {
                iterations: it,
                residual: worst,
            });
        }
        it += 1;
        for &k in &active {
            apply(&p[col(k)], &mut ap)?;
            let pap = dot(&p[col(k)], &ap);
            if pap.is_nan() || pap <= 0.0 {
                return Err(SolveError::NotPositiveDefinite {
                    dof: 0,
                    particle: 0,
                });
            }
            let alpha = rz[k] / pap;
            let o = k * nd;
            for i in 0..nd {
                x[o + i] += alpha * p[o + i];
                r[o + i] -= alpha * ap[i];
            }
            rr[k] = dot(&r[col(k)], &r[col(k)]);
        }
        z.copy_from_slice(&r);
        precondition(&mut z);
        for &k in &active {
            let rz_new = dot(&r[col(k)], &z[col(k)]);
            let beta = rz_new / rz[k];
            rz[k] = rz_new;
            let o = k * nd;
            for i in 0..nd {
                p[o + i] = z[o + i] + beta * p[o + i];
            }
        }
    }
    let residual = (0..nrhs).map(|k| relative(rr[k], k)).fold(0.0, f64::max);
    Ok(SolveInfo {
        iterations: it,
        residual,
    })
}

/// The block-sparse symmetric resistance matrix of `n` particles with `d` dofs each.
pub struct SparseResistance {
    n: usize,
    d: usize,
    diag: Vec<f64>,
    blocks: Vec<OffBlock>,
    off: Vec<f64>,
    cache: Option<CholeskyCache>,
    /// Whether values changed since the last factorisation.
    dirty: bool,
    stats: FactorStats,
    order: Vec<u32>,
    /// The matrix is expected to fill in little (the strong part of
    /// [`SparseResistance::strong_part_into`]): factorise column by column unless the fill
    /// makes dense supernodes pay (faer's flop rule, [`LITTLE_FILL_SUPERNODAL_THRESHOLD`]).
    little_fill: bool,
}

impl std::fmt::Debug for SparseResistance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseResistance")
            .field("particles", &self.n)
            .field("dofs_per_particle", &self.d)
            .field("pair_blocks", &self.blocks.len())
            .field("stats", &self.stats)
            .finish()
    }
}

/// Drag diagonal of one particle of radius `a` for `d` dofs: translation `a`, rotation
/// `(4/3) a³` (units 6πη0). `d = 2` is the 2D monolayer without rotation, `d = 3` the 2D
/// monolayer with its rotation (a 3D system without rotations sets its own diagonal).
pub fn drag_diagonal(a: f64, d: usize) -> [f64; 6] {
    let t = a;
    let r = 4.0 / 3.0 * a * a * a;
    if d == 2 {
        [t, t, 0.0, 0.0, 0.0, 0.0]
    } else if d == 3 {
        [t, t, r, 0.0, 0.0, 0.0]
    } else {
        [t, t, t, r, r, r]
    }
}

impl SparseResistance {
    /// An empty (all-zero) matrix of `n_particles` particles with `dofs_per_particle` = 3 (2D)
    /// or 6 (3D).
    pub fn new(n_particles: usize, dofs_per_particle: usize) -> Result<Self, SolveError> {
        if !matches!(dofs_per_particle, 2 | 3 | 6) {
            return Err(SolveError::Dofs(dofs_per_particle));
        }
        if n_particles > u32::MAX as usize {
            return Err(SolveError::OutOfRange {
                index: n_particles,
                particles: u32::MAX as usize,
            });
        }
        let d = dofs_per_particle;
        Ok(SparseResistance {
            n: n_particles,
            d,
            diag: vec![0.0; n_particles * d * d],
            blocks: Vec::new(),
            off: Vec::new(),
            cache: None,
            dirty: true,
            stats: FactorStats::default(),
            order: Vec::new(),
            little_fill: false,
        })
    }

    /// Number of particles.
    pub fn particles(&self) -> usize {
        self.n
    }

    /// Dofs per particle (3 or 6).
    pub fn dofs_per_particle(&self) -> usize {
        self.d
    }

    /// Size of the linear system, `n · d`.
    pub fn dofs(&self) -> usize {
        self.n * self.d
    }

    /// Number of pair blocks added since the last [`SparseResistance::clear`] (repeats and
    /// pattern-only pairs included).
    pub fn pair_blocks(&self) -> usize {
        self.blocks.len()
    }

    /// Counters of the Cholesky path.
    pub fn stats(&self) -> FactorStats {
        self.stats
    }

    /// Zeroes all values and forgets the pairs; the cached symbolic analysis is kept and reused
    /// by the next [`SparseResistance::factor`] if the new pairs form the same pattern.
    pub fn clear(&mut self) {
        self.diag.iter_mut().for_each(|x| *x = 0.0);
        self.blocks.clear();
        self.off.clear();
        self.dirty = true;
    }

    fn check(&self, i: usize) -> Result<(), SolveError> {
        if i >= self.n {
            Err(SolveError::OutOfRange {
                index: i,
                particles: self.n,
            })
        } else {
            Ok(())
        }
    }

    /// Adds a `d × d` row-major block to particle i's diagonal block.
    pub fn add_diagonal(&mut self, i: usize, block: &[f64]) -> Result<(), SolveError> {
        self.check(i)?;
        let dd = self.d * self.d;
        if block.len() != dd {
            return Err(SolveError::Size {
                what: "diagonal block",
                got: block.len(),
                expected: dd,
            });
        }
        for (x, b) in self.diag[i * dd..(i + 1) * dd].iter_mut().zip(block) {
            *x += b;
        }
        self.dirty = true;
        Ok(())
    }

    /// Adds `values` (length d) to the diagonal entries of particle i.
    pub fn add_diagonal_entries(&mut self, i: usize, values: &[f64]) -> Result<(), SolveError> {
        self.check(i)?;
        if values.len() != self.d {
            return Err(SolveError::Size {
                what: "diagonal entries",
                got: values.len(),
                expected: self.d,
            });
        }
        let d = self.d;
        for (k, v) in values.iter().enumerate() {
            self.diag[i * d * d + k * d + k] += v;
        }
        self.dirty = true;
        Ok(())
    }

    /// Adds the one-body Stokes drag of every particle (`radii.len()` must be n).
    pub fn add_drag(&mut self, radii: &[f64]) -> Result<(), SolveError> {
        if radii.len() != self.n {
            return Err(SolveError::Size {
                what: "radii",
                got: radii.len(),
                expected: self.n,
            });
        }
        let d = self.d;
        for (i, &a) in radii.iter().enumerate() {
            let dg = drag_diagonal(a, d);
            self.add_diagonal_entries(i, &dg[..d])?;
        }
        Ok(())
    }

    fn push_block(&mut self, lo: usize, hi: usize) -> usize {
        let start = self.off.len();
        self.off.resize(start + self.d * self.d, 0.0);
        self.blocks.push(OffBlock {
            lo: lo as u32,
            hi: hi as u32,
            start,
        });
        start
    }

    /// Adds a symmetric `2d × 2d` pair matrix (row-major, dofs `[i, j]`): its `(i,i)` and
    /// `(j,j)` parts go to the diagonal blocks, its `(i,j)` part to the pair's off-diagonal
    /// block (the `(j,i)` part is taken to be its transpose).
    pub fn add_pair_block(&mut self, i: usize, j: usize, block: &[f64]) -> Result<(), SolveError> {
        self.check(i)?;
        self.check(j)?;
        if i == j {
            return Err(SolveError::SelfPair { index: i });
        }
        let d = self.d;
        let w = 2 * d;
        if block.len() != w * w {
            return Err(SolveError::Size {
                what: "pair block",
                got: block.len(),
                expected: w * w,
            });
        }
        let dd = d * d;
        for r in 0..d {
            for c in 0..d {
                self.diag[i * dd + r * d + c] += block[r * w + c];
                self.diag[j * dd + r * d + c] += block[(d + r) * w + d + c];
            }
        }
        let (lo, hi) = if i < j { (i, j) } else { (j, i) };
        let start = self.push_block(lo, hi);
        for r in 0..d {
            for c in 0..d {
                // R[lo, hi](r, c): for i < j that is block (i, j) = rows r, cols d + c.
                self.off[start + r * d + c] = if i < j {
                    block[r * w + d + c]
                } else {
                    block[(d + r) * w + c]
                };
            }
        }
        self.dirty = true;
        Ok(())
    }

    /// Adds a lubrication / dashpot pair (its 12×12 matrix in 3D, the 6×6 monolayer matrix
    /// in 2D; for `d = 2` the translational 4×4 part of the monolayer matrix).
    pub fn add_pair(&mut self, i: usize, j: usize, p: &PairResistance) -> Result<(), SolveError> {
        if self.d == 2 {
            let m = p.matrix_2d();
            const K: [usize; 4] = [0, 1, 3, 4];
            let t = nalgebra::Matrix4::from_fn(|r, c| m[(K[r], K[c])]);
            self.add_pair_block(i, j, t.as_slice())
        } else if self.d == 6 {
            let m = p.matrix_3d();
            // Symmetric: nalgebra's column-major storage equals row-major.
            self.add_pair_block(i, j, m.as_slice())
        } else {
            let m = p.matrix_2d();
            self.add_pair_block(i, j, m.as_slice())
        }
    }

    /// Registers pair (i, j) in the sparsity pattern without values (a structural zero), so that
    /// a neighbour-list superset keeps the pattern, and the symbolic analysis, from step to step.
    pub fn add_pair_pattern(&mut self, i: usize, j: usize) -> Result<(), SolveError> {
        self.check(i)?;
        self.check(j)?;
        if i == j {
            return Err(SolveError::SelfPair { index: i });
        }
        let (lo, hi) = if i < j { (i, j) } else { (j, i) };
        self.blocks.push(OffBlock {
            lo: lo as u32,
            hi: hi as u32,
            start: usize::MAX,
        });
        self.dirty = true;
        Ok(())
    }

    /// `y = R x` (both of length n·d).
    pub fn apply(&self, x: &[f64], y: &mut [f64]) -> Result<(), SolveError> {
        let nd = self.dofs();
        for (what, len) in [("x", x.len()), ("y", y.len())] {
            if len != nd {
                return Err(SolveError::Size {
                    what,
                    got: len,
                    expected: nd,
                });
            }
        }
        // The block size as a constant, so that the block loops unroll (the product is the
        // inner loop of the iterative solvers).
        match self.d {
            2 => self.apply_blocks::<2>(x, y),
            3 => self.apply_blocks::<3>(x, y),
            _ => self.apply_blocks::<6>(x, y),
        }
        Ok(())
    }

    fn apply_blocks<const D: usize>(&self, x: &[f64], y: &mut [f64]) {
        let dd = D * D;
        for ((yi, xi), b) in y
            .chunks_exact_mut(D)
            .zip(x.chunks_exact(D))
            .zip(self.diag.chunks_exact(dd))
        {
            for r in 0..D {
                yi[r] = (0..D).map(|c| b[r * D + c] * xi[c]).sum();
            }
        }
        for blk in &self.blocks {
            if blk.start == usize::MAX {
                continue;
            }
            let b = &self.off[blk.start..blk.start + dd];
            let (lo, hi) = (blk.lo as usize * D, blk.hi as usize * D);
            let xl: [f64; D] = x[lo..lo + D].try_into().expect("D entries");
            let xh: [f64; D] = x[hi..hi + D].try_into().expect("D entries");
            let mut yl = [0.0; D];
            let mut yh = [0.0; D];
            for r in 0..D {
                for c in 0..D {
                    yl[r] += b[r * D + c] * xh[c];
                    yh[c] += b[r * D + c] * xl[r];
                }
            }
            for (t, v) in y[lo..lo + D].iter_mut().zip(yl) {
                *t += v;
            }
            for (t, v) in y[hi..hi + D].iter_mut().zip(yh) {
                *t += v;
            }
        }
    }

    /// The assembled matrix as a dense nalgebra matrix (for tests and small checks).
    pub fn to_dense(&self) -> DMatrix<f64> {
        let d = self.d;
        let dd = d * d;
        let mut m = DMatrix::zeros(self.dofs(), self.dofs());
        for i in 0..self.n {
            for r in 0..d {
                for c in 0..d {
                    m[(i * d + r, i * d + c)] += self.diag[i * dd + r * d + c];
                }
            }
        }
        for blk in &self.blocks {
            if blk.start == usize::MAX {
                continue;
            }
            let (lo, hi) = (blk.lo as usize * d, blk.hi as usize * d);
            for r in 0..d {
                for c in 0..d {
                    let v = self.off[blk.start + r * d + c];
                    m[(lo + r, hi + c)] += v;
                    m[(hi + c, lo + r)] += v;
                }
            }
        }
        m
    }

    /// The dissipation `xᵀ R x` (≥ 0 for a physical matrix).
    pub fn dissipation(&self, x: &[f64]) -> Result<f64, SolveError> {
        let mut y = vec![0.0; self.dofs()];
        self.apply(x, &mut y)?;
        Ok(x.iter().zip(&y).map(|(a, b)| a * b).sum())
    }

    /// Sorts the pair blocks by (column, row) into `self.order`, and returns the deduplicated
    /// keys and block-column pointers.
    fn pattern(&mut self) -> (Vec<(u32, u32)>, Vec<usize>) {
        let blocks = &self.blocks;
        self.order.clear();
        self.order.extend(0..blocks.len() as u32);
        self.order
            .sort_unstable_by_key(|&k| (blocks[k as usize].hi, blocks[k as usize].lo));
        let mut keys: Vec<(u32, u32)> = Vec::with_capacity(blocks.len());
        for &k in &self.order {
            let b = &blocks[k as usize];
            if keys.last() != Some(&(b.hi, b.lo)) {
                keys.push((b.hi, b.lo));
            }
        }
        let mut block_col = vec![0usize; self.n + 1];
        for &(hi, _) in &keys {
            block_col[hi as usize + 1] += 1;
        }
        for p in 0..self.n {
            block_col[p + 1] += block_col[p];
        }
        (keys, block_col)
    }

    /// The fill-reducing ordering computed on the particle graph (one node per particle, one
    /// edge per coupled pair) and expanded to the dofs, a particle's dofs kept together: AMD
    /// on a d²-times smaller graph, and whole d×d blocks in every supernode.
    fn block_amd(
        &self,
        keys: &[(u32, u32)],
        block_col: &[usize],
    ) -> Result<(Vec<usize>, Vec<usize>), SolveError> {
        let n = self.n;
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(keys.len() + n);
        col_ptr.push(0usize);
        for p in 0..n {
            row_idx.extend(
                keys[block_col[p]..block_col[p + 1]]
                    .iter()
                    .map(|&(_, lo)| lo as usize),
            );
            row_idx.push(p);
            col_ptr.push(row_idx.len());
        }
        let graph = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let mut perm = vec![0usize; n];
        let mut perm_inv = vec![0usize; n];
        let mut mem = MemBuffer::try_new(faer::sparse::linalg::amd::order_scratch::<usize>(
            n,
            row_idx.len(),
        ))
        .map_err(|e| SolveError::Backend(format!("{e:?}")))?;
        faer::sparse::linalg::amd::order(
            &mut perm,
            &mut perm_inv,
            graph,
            Default::default(),
            MemStack::new(&mut mem),
        )
        .map_err(|e| SolveError::Backend(format!("{e:?}")))?;
        let d = self.d;
        let mut fwd = Vec::with_capacity(n * d);
        for &b in &perm {
            fwd.extend(b * d..b * d + d);
        }
        let mut inv = vec![0usize; n * d];
        for (k, &f) in fwd.iter().enumerate() {
            inv[f] = k;
        }
        Ok((fwd, inv))
    }

    fn symbolic_for(
        &self,
        keys: Vec<(u32, u32)>,
        block_col: Vec<usize>,
    ) -> Result<CholeskyCache, SolveError> {
        let d = self.d;
        let nd = self.dofs();
        let mut col_ptr = Vec::with_capacity(nd + 1);
        let mut row_idx = Vec::with_capacity(keys.len() * d * d + self.n * d * (d + 1) / 2);
        col_ptr.push(0usize);
        for p in 0..self.n {
            for k in 0..d {
                for &(_, lo) in &keys[block_col[p]..block_col[p + 1]] {
                    row_idx.extend(lo as usize * d..lo as usize * d + d);
                }
                row_idx.extend(p * d..=p * d + k);
                col_ptr.push(row_idx.len());
            }
        }
        let pattern = SymbolicSparseColMatRef::new_checked(nd, nd, &col_ptr, None, &row_idx);
        // The fill-reducing ordering is computed on the particle graph and expanded to the
        // dofs, and the factor is supernodal (the d×d blocks of a particle share their
        // pattern): both measured fastest on the lubricated matrices.
        let (fwd, inv) = self.block_amd(&keys, &block_col)?;
        let ordering = SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(&fwd, &inv, nd));
        let threshold = if self.little_fill {
            LITTLE_FILL_SUPERNODAL_THRESHOLD
        } else {
            SupernodalThreshold::FORCE_SUPERNODAL
        };
        let symbolic = factorize_symbolic_cholesky(
            pattern,
            Side::Upper,
            ordering,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: threshold,
                ..Default::default()
            },
        )
        .map_err(|e| SolveError::Backend(format!("{e:?}")))?;
        let scratch = symbolic
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(2, Par::Seq));
        let mem = MemBuffer::try_new(scratch).map_err(|e| SolveError::Backend(format!("{e:?}")))?;
        let l_values = vec![0.0; symbolic.len_val()];
        let values = vec![0.0; row_idx.len()];
        Ok(CholeskyCache {
            keys,
            block_col,
            col_ptr,
            row_idx,
            values,
            symbolic,
            l_values,
            mem,
            valid: false,
            blocked: None,
        })
    }

    /// The symbolic analysis of the current pattern (reused when it is the previous one's);
    /// whether it was reused.
    fn analyse(&mut self) -> Result<bool, SolveError> {
        let (keys, block_col) = self.pattern();
        let reuse = matches!(&self.cache, Some(c) if c.keys == keys);
        if !reuse {
            self.cache = None;
            let clock = std::time::Instant::now();
            let cache = self.symbolic_for(keys, block_col)?;
            self.stats.symbolic += 1;
            self.stats.symbolic_seconds += clock.elapsed().as_secs_f64();
            self.cache = Some(cache);
        }
        Ok(reuse)
    }

    /// Stored entries of the factor over stored entries of the matrix (upper triangle) for the
    /// current pattern, from its symbolic analysis (which [`SparseResistance::factor`] then
    /// reuses): 1 when nothing fills in.
    pub fn fill_ratio(&mut self) -> Result<f64, SolveError> {
        self.analyse()?;
        let cache = self.cache.as_ref().expect("analyse sets the cache");
        Ok(cache.symbolic.len_val() as f64 / cache.row_idx.len().max(1) as f64)
    }

    /// Numeric Cholesky factorisation of the current values. The symbolic analysis is reused
    /// when the pattern (the set of pairs, values or not) is that of the previous call.
    pub fn factor(&mut self) -> Result<FactorStats, SolveError> {
        let reuse = self.analyse()?;
        self.stats.reused_symbolic = reuse;
        let d = self.d;
        let dd = d * d;
        let n = self.n;
        for i in 0..n {
            if !self.diag[i * dd..(i + 1) * dd]
                .iter()
                .all(|x| x.is_finite())
            {
                return Err(SolveError::NonFinite { particle: i });
            }
        }
        for b in &self.blocks {
            if b.start != usize::MAX
                && !self.off[b.start..b.start + dd]
                    .iter()
                    .all(|x| x.is_finite())
            {
                return Err(SolveError::NonFinite {
                    particle: b.lo as usize,
                });
            }
        }
        let cache = self.cache.as_mut().expect("cache was just set");
        cache.valid = false;
        // Regrouped again below once the new factor exists (never left from an older one).
        cache.blocked = None;
        // Fill the CSC values column by column; repeated pairs are consecutive in `order`.
        let mut pos = 0usize;
        let mut ord = 0usize;
        for p in 0..n {
            let first_ord = ord;
            let nb = cache.block_col[p + 1] - cache.block_col[p];
            for k in 0..d {
                ord = first_ord;
                for kb in 0..nb {
                    let key = cache.keys[cache.block_col[p] + kb];
                    let base = pos;
                    cache.values[base..base + d]
                        .iter_mut()
                        .for_each(|v| *v = 0.0);
                    while ord < self.order.len() {
                        let b = &self.blocks[self.order[ord] as usize];
                        if (b.hi, b.lo) != key {
                            break;
                        }
                        if b.start != usize::MAX {
                            for r in 0..d {
                                cache.values[base + r] += self.off[b.start + r * d + k];
                            }
                        }
                        ord += 1;
                    }
                    pos += d;
                }
                for r in 0..=k {
                    cache.values[pos] = self.diag[p * dd + r * d + k];
                    pos += 1;
                }
            }
        }
        debug_assert_eq!(pos, cache.values.len());
        let nd = self.n * d;
        let pattern =
            SymbolicSparseColMatRef::new_checked(nd, nd, &cache.col_ptr, None, &cache.row_idx);
        let a = SparseColMatRef::new(pattern, &cache.values);
        let result = cache.symbolic.factorize_numeric_llt::<f64>(
            &mut cache.l_values,
            a,
            Side::Upper,
            Default::default(),
            Par::Seq,
            MemStack::new(&mut cache.mem),
            Default::default(),
        );
        self.stats.numeric += 1;
        if let Err(e) = result {
            let faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } = e;
            let dof = match cache.symbolic.perm() {
                Some(perm) => perm.arrays().0[index],
                None => index,
            };
            return Err(SolveError::NotPositiveDefinite {
                dof,
                particle: dof / d,
            });
        }
        if self.little_fill {
            if let (SymbolicCholeskyRaw::Simplicial(l), Some(perm)) =
                (cache.symbolic.raw(), cache.symbolic.perm())
            {
                cache.blocked = BlockFactor::from_columns(
                    d,
                    l.col_ptr(),
                    l.row_idx(),
                    &cache.l_values,
                    perm.arrays().0,
                );
            }
        }
        cache.valid = true;
        self.dirty = false;
        self.stats.nnz_matrix = cache.values.len();
        self.stats.nnz_factor = cache.symbolic.len_val();
        self.stats.supernodal = matches!(cache.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_));
        Ok(self.stats)
    }

    /// Solves `R x = b` in place (`rhs` holds b on entry, x on return) with the current
    /// factorisation.
    pub fn solve(&mut self, rhs: &mut [f64]) -> Result<(), SolveError> {
        self.solve_multi(rhs, 1)
    }

    /// Solves for `nrhs` right-hand sides stored column after column in `rhs`
    /// (length n·d·nrhs), with one factorisation.
    pub fn solve_multi(&mut self, rhs: &mut [f64], nrhs: usize) -> Result<(), SolveError> {
        let nd = self.dofs();
        if rhs.len() != nd * nrhs {
            return Err(SolveError::Size {
                what: "right-hand side",
                got: rhs.len(),
                expected: nd * nrhs,
            });
        }
        if self.dirty {
            return Err(SolveError::NotFactored);
        }
        let cache = match &mut self.cache {
            Some(c) if c.valid => c,
            _ => return Err(SolveError::NotFactored),
        };
        if nrhs == 0 || nd == 0 {
            return Ok(());
        }
        let need = cache.symbolic.solve_in_place_scratch::<f64>(nrhs, Par::Seq);
        if nrhs > 2 {
            cache.mem = MemBuffer::try_new(
                need.or(cache
                    .symbolic
                    .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())),
            )
            .map_err(|e| SolveError::Backend(format!("{e:?}")))?;
        }
        let llt = LltRef::new(&cache.symbolic, &cache.l_values);
        let m = MatMut::from_column_major_slice_mut(rhs, nd, nrhs);
        llt.solve_in_place_with_conj(Conj::No, m, Par::Seq, MemStack::new(&mut cache.mem));
        Ok(())
    }

    /// Solves `R x = b` with the chosen method; `x` holds the initial guess on entry (used by
    /// CG only). Cholesky factorises first if the values changed.
    pub fn solve_with(
        &mut self,
        method: Method,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<SolveInfo, SolveError> {
        match method {
            Method::Cholesky => {
                if x.len() != b.len() {
                    return Err(SolveError::Size {
                        what: "x",
                        got: x.len(),
                        expected: b.len(),
                    });
                }
                if self.dirty || !matches!(&self.cache, Some(c) if c.valid) {
                    self.factor()?;
                }
                x.copy_from_slice(b);
                self.solve(x)?;
                Ok(SolveInfo::default())
            }
            Method::Pcg(opts) => self.pcg(b, x, &opts),
        }
    }

    /// Whether a Cholesky factor is held: of the current values, or of earlier ones when the
    /// values changed since (see [`SparseResistance::pcg_with_factor`]).
    pub fn has_factor(&self) -> bool {
        matches!(&self.cache, Some(c) if c.valid)
    }

    /// Conjugate gradients for `nrhs ≤ 2` right-hand sides at once (columns of `b`, of length
    /// n·d each; `x` holds the guesses on entry, the solutions on return), preconditioned by
    /// the held Cholesky factor, which may be that of an earlier matrix: the factor of a
    /// nearby matrix leaves the preconditioned operator close to the identity, so a few
    /// iterations replace a factorisation. It stops when `|b − A x| ≤ tolerance · |b|` for
    /// every column.
    pub fn pcg_with_factor(
        &mut self,
        b: &[f64],
        x: &mut [f64],
        nrhs: usize,
        opts: &PcgOptions,
    ) -> Result<SolveInfo, SolveError> {
        if !self.has_factor() || nrhs > 2 {
            return Err(SolveError::NotFactored);
        }
        // The factor is moved out for the duration, so that the operator can be borrowed.
        let mut cache = self.cache.take().expect("checked by has_factor");
        let info = self.cg_with(&mut cache, b, x, nrhs, opts);
        self.cache = Some(cache);
        info
    }

    /// Conjugate gradients on this matrix preconditioned by the factor in `cache`.
    fn cg_with(
        &self,
        cache: &mut CholeskyCache,
        b: &[f64],
        x: &mut [f64],
        nrhs: usize,
        opts: &PcgOptions,
    ) -> Result<SolveInfo, SolveError> {
        let nd = self.dofs();
        block_cg(
            nd,
            nrhs,
            b,
            x,
            opts,
            |v, y| self.apply(v, y),
            |z| cache.precondition(z, nd, nrhs),
        )
    }

    /// Writes into `out` this matrix without its weak couplings: every diagonal block as it
    /// is, and only the pair blocks whose largest entry reaches `keep` times the smaller of
    /// the two particles' first diagonal entries. Each pair's matrix is positive semidefinite
    /// and stays so without its off-diagonal block, so `out` is positive definite whenever
    /// this matrix is; its factor is far sparser and preconditions conjugate gradients on the
    /// whole matrix ([`SparseResistance::pcg_preconditioned_by`]).
    pub fn strong_part_into(&self, keep: f64, out: &mut SparseResistance) {
        if out.n != self.n || out.d != self.d {
            *out = SparseResistance::new(self.n, self.d).expect("same shape as a valid matrix");
        }
        out.little_fill = true;
        let d = self.d;
        let dd = d * d;
        out.diag.copy_from_slice(&self.diag);
        out.blocks.clear();
        out.off.clear();
        out.dirty = true;
        for b in &self.blocks {
            if b.start == usize::MAX {
                continue;
            }
            let block = &self.off[b.start..b.start + dd];
            let largest = block.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let scale = self.diag[b.lo as usize * dd].min(self.diag[b.hi as usize * dd]);
            if largest >= keep * scale {
                let start = out.push_block(b.lo as usize, b.hi as usize);
                out.off[start..start + dd].copy_from_slice(block);
            }
        }
    }

    /// Conjugate gradients on this matrix for `nrhs ≤ 2` right-hand sides (as
    /// [`SparseResistance::pcg_with_factor`]), preconditioned by the factor held by `pre`
    /// (see [`SparseResistance::strong_part_into`]).
    pub fn pcg_preconditioned_by(
        &self,
        pre: &mut SparseResistance,
        b: &[f64],
        x: &mut [f64],
        nrhs: usize,
        opts: &PcgOptions,
    ) -> Result<SolveInfo, SolveError> {
        if !pre.has_factor() || pre.dofs() != self.dofs() || nrhs > 2 {
            return Err(SolveError::NotFactored);
        }
        let cache = pre.cache.as_mut().expect("checked by has_factor");
        self.cg_with(cache, b, x, nrhs, opts)
    }

    /// The inverses of the diagonal blocks (row-major), the block-Jacobi preconditioner.
    fn inverse_diagonal(&self) -> Result<Vec<f64>, SolveError> {
        let d = self.d;
        let dd = d * d;
        let mut inv = vec![0.0; self.n * dd];
        for i in 0..self.n {
            let m = DMatrix::from_row_slice(d, d, &self.diag[i * dd..(i + 1) * dd]);
            let c = m.cholesky().ok_or(SolveError::NotPositiveDefinite {
                dof: i * d,
                particle: i,
            })?;
            let mi = c.inverse();
            for r in 0..d {
                for s in 0..d {
                    inv[i * dd + r * d + s] = mi[(r, s)];
                }
            }
        }
        Ok(inv)
    }

    /// Block-Jacobi preconditioned conjugate gradients for `R x = b`, starting from `x`.
    pub fn pcg(
        &self,
        b: &[f64],
        x: &mut [f64],
        opts: &PcgOptions,
    ) -> Result<SolveInfo, SolveError> {
        let inv = self.inverse_diagonal()?;
        let d = self.d;
        let dd = d * d;
        let mut r = [0.0; 6];
        let jacobi = |z: &mut [f64]| {
            for (i, zi) in z.chunks_exact_mut(d).enumerate() {
                r[..d].copy_from_slice(zi);
                for (k, v) in zi.iter_mut().enumerate() {
                    *v = (0..d).map(|c| inv[i * dd + k * d + c] * r[c]).sum();
                }
            }
        };
        block_cg(self.dofs(), 1, b, x, opts, |v, y| self.apply(v, y), jacobi)
    }
}

#[cfg(test)]
mod block_factor_tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A random sparse SPD matrix of `n` particles with `d` dofs: unit diagonals plus PSD pair
    /// blocks `[[A, −A], [−A, A]]`, `A = B Bᵀ`, on random pairs near each other in index (a
    /// band, which fills in little, as the strong part does).
    fn random_spd(n: usize, d: usize, pairs: usize, rng: &mut ChaCha8Rng) -> SparseResistance {
        let mut m = SparseResistance::new(n, d).unwrap();
        for i in 0..n {
            m.add_diagonal_entries(i, &vec![1.0; d]).unwrap();
        }
        let w = 2 * d;
        for _ in 0..pairs {
            let i = rng.gen_range(0..n);
            let j = (i + rng.gen_range(1..4)) % n;
            let b: Vec<f64> = (0..d * d).map(|_| rng.gen::<f64>() - 0.5).collect();
            let mut block = vec![0.0; w * w];
            for r in 0..d {
                for c in 0..d {
                    let a: f64 = (0..d).map(|k| b[r * d + k] * b[c * d + k]).sum::<f64>() * 5.0;
                    block[r * w + c] = a;
                    block[(d + r) * w + d + c] = a;
                    block[r * w + d + c] = -a;
                    block[(d + r) * w + c] = -a;
                }
            }
            m.add_pair_block(i, j, &block).unwrap();
        }
        m
    }

    #[test]
    fn the_blocked_factor_solves_as_the_column_factor_does() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for (d, n, pairs) in [(2, 40, 70), (3, 60, 100), (6, 50, 90), (6, 5, 12)] {
            let full = random_spd(n, d, pairs, &mut rng);
            let mut strong = SparseResistance::new(n, d).unwrap();
            full.strong_part_into(0.0, &mut strong);
            strong.factor().unwrap();
            let nd = n * d;
            let b: Vec<f64> = (0..2 * nd).map(|_| rng.gen::<f64>() - 0.5).collect();
            let cache = strong.cache.as_mut().unwrap();
            assert!(
                cache.blocked.is_some(),
                "d = {d}: a little-fill factor is regrouped"
            );
            let mut blocked = b.clone();
            cache.precondition(&mut blocked, nd, 2);
            let regrouped = cache.blocked.take();
            let mut by_columns = b.clone();
            cache.precondition(&mut by_columns, nd, 2);
            cache.blocked = regrouped;
            let scale = by_columns.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (k, (x, y)) in blocked.iter().zip(&by_columns).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-12 * scale,
                    "d = {d}, entry {k}: {x} against {y}"
                );
            }
            // And it is the inverse: R_strong z = b.
            let mut back = vec![0.0; nd];
            strong.apply(&blocked[..nd], &mut back).unwrap();
            for (x, y) in back.iter().zip(&b[..nd]) {
                assert!((x - y).abs() <= 1e-9, "d = {d}: {x} against {y}");
            }
        }
    }

    #[test]
    fn a_factor_whose_permutation_splits_a_particle_is_not_regrouped() {
        // d = 2, two particles: new dof order 0, 2, 1, 3 mixes them.
        let col_ptr = [0, 1, 2, 3, 4];
        let row_idx = [0, 1, 2, 3];
        let values = [1.0; 4];
        assert!(BlockFactor::from_columns(2, &col_ptr, &row_idx, &values, &[0, 2, 1, 3]).is_none());
        assert!(BlockFactor::from_columns(2, &col_ptr, &row_idx, &values, &[2, 3, 0, 1]).is_some());
    }
}
