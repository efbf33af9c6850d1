//! The velocity solve behind one trait, [`ResistanceSolver`]: each step solves the symmetric
//! positive-definite system `R (U − U∞) = F` for the disturbance velocities of all particles.
//!
//! `R` is the one-body Stokes drag on the diagonal (translation `a_i`, rotation `(4/3) a_i³`
//! in units of 6πη0) plus pair blocks. At the `drag` fidelity the only pair blocks are the
//! contact dashpots in the form `Bᵀ D B`, where `B q` is the pair's relative surface velocity
//! and `D = γ_n nn + γ_t (I − nn)` ([`PairResistance`], solved by [`DragSolver`]). The
//! `normal` and `full` levels pass the lubrication tensor blocks of
//! [`crate::lubrication`] instead ([`TensorPair`], for gaps and for the contact dashpots
//! alike), which [`crate::sparse_hydro::SparseSolver`] assembles into the sparse matrix of
//! [`crate::sparse_solve`] and factorises once per step for both right-hand sides.

use crate::contact::relative_velocity;
use crate::error::SimError;
use crate::lubrication::{PairResistance as TensorResistance, PairStresslet};
use crate::space::{Gen, Space};
use nalgebra::{Matrix3, Vector3};

/// A pair resistance block of the form `Bᵀ D B` (a dashpot, or a lubrication pair frozen to
/// that structure).
#[derive(Clone, Copy, Debug)]
pub struct PairResistance<S: Space> {
    /// First particle.
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// Unit normal from i to j.
    pub n: S::Vector,
    /// Radius of i (lever arm).
    pub ai: f64,
    /// Radius of j.
    pub aj: f64,
    /// Resistance to normal relative velocity.
    pub normal: f64,
    /// Resistance to tangential relative surface velocity.
    pub tangential: f64,
    /// Relative surface velocity of the imposed flow per unit γ̇.
    pub affine: S::Vector,
}

impl<S: Space> PairResistance<S> {
    /// `D v`: the force on i for relative surface velocity v.
    pub fn force(&self, v: S::Vector) -> S::Vector {
        let vn = S::dot(self.n, v);
        self.n * (self.normal * vn) + (v - self.n * vn) * self.tangential
    }
}

/// Adds force `f` on i, `−f` on j and the torques `a_i n × f`, `a_j n × f`.
#[inline]
pub fn scatter_pair<S: Space>(
    i: usize,
    j: usize,
    n: S::Vector,
    ai: f64,
    aj: f64,
    f: S::Vector,
    out: &mut [Gen<S>],
) {
    let t = S::cross(n, f);
    out[i].v += f;
    out[j].v -= f;
    out[i].w += t * ai;
    out[j].w += t * aj;
}

/// A pair coupled by the full lubrication tensor structure (a lubricating gap, or a contact
/// dashpot at the `normal`/`full` levels). Always in 3D components; the 2D monolayer uses the
/// in-plane restriction (`U_x, U_y, Ω_z`).
#[derive(Clone, Copy, Debug)]
pub struct TensorPair {
    /// First particle.
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// The pair's resistance blocks (`X^A`, and `Y^A, Y^B, Y^C` at the full level).
    pub resistance: TensorResistance,
    /// Forces and torques `[F_i, T_i, F_j, T_j]` on the particles per unit γ̇ from the imposed
    /// flow: `G̃ : E∞` for a lubricating gap, `−R · (affine motion)` for a contact dashpot
    /// (which resists the total relative motion).
    pub rate_forces: [Vector3<f64>; 4],
    /// The stresslet couplings of a lubricating gap; `None` for a contact dashpot, whose
    /// stress is counted as contact stress `sym(r ⊗ f)` by the caller.
    pub stresslet: Option<PairStresslet>,
}

impl TensorPair {
    /// The forces and torques `[F_i, T_i, F_j, T_j]` on the particles for disturbance motion
    /// `q` at shear rate `rate`: `−R q + rate · rate_forces`.
    pub fn forces<S: Space>(&self, qi: &Gen<S>, qj: &Gen<S>, rate: f64) -> [Vector3<f64>; 4] {
        let v = |x: S::Vector| Vector3::from(S::to3(x));
        let w = |x: S::Ang| Vector3::from(S::ang_to3(x));
        let r = self
            .resistance
            .resist(&v(qi.v), &w(qi.w), &v(qj.v), &w(qj.w));
        let mut out = [Vector3::zeros(); 4];
        for k in 0..4 {
            out[k] = self.rate_forces[k] * rate - r[k];
        }
        out
    }
}

/// What a solver needs to know about the configuration of one step.
#[derive(Clone, Copy, Debug)]
pub struct HydroProblem<'a, S: Space> {
    /// Particle radii.
    pub radii: &'a [f64],
    /// Pair resistance blocks of the `Bᵀ D B` form (contact dashpots at the drag level).
    pub pairs: &'a [PairResistance<S>],
    /// Pairs with the lubrication tensor structure (`normal`/`full` levels).
    pub tensor_pairs: &'a [TensorPair],
}

/// Cost of one solve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveStats {
    /// Iterations (1 for a direct solve).
    pub iterations: usize,
    /// Final relative residual `|R q − F| / |F|`.
    pub residual: f64,
}

/// The velocity solve: prepared once per step, then applied to several right-hand sides (the
/// rate-independent forces and the rate-proportional ones).
pub trait ResistanceSolver<S: Space>: Send {
    /// Name for logs (`drag`, ...).
    fn name(&self) -> &'static str;
    /// Takes the step's configuration (assembly and factorisation go here).
    fn prepare(&mut self, problem: &HydroProblem<S>) -> Result<(), SimError>;
    /// `out = R q`.
    fn apply(&self, q: &[Gen<S>], out: &mut [Gen<S>]);
    /// Adds the hydrodynamic forces of the imposed flow per unit γ̇ (`R_FE : E∞` and the pair
    /// blocks' resistance to the affine relative velocity) to `out`.
    fn add_rate_forces(&self, out: &mut [Gen<S>]);
    /// Solves `R q = rhs`; on entry `q` holds an initial guess (zeros, or the previous step's
    /// solution), which iterative solvers start from.
    fn solve(&mut self, rhs: &[Gen<S>], q: &mut [Gen<S>]) -> Result<SolveStats, SimError>;
    /// Solves for the two right-hand sides of the stress-control split at once (a direct
    /// solver factorises once for both). The default solves them one after the other.
    fn solve_both(
        &mut self,
        rhs0: &[Gen<S>],
        q0: &mut [Gen<S>],
        rhs1: &[Gen<S>],
        q1: &mut [Gen<S>],
    ) -> Result<(SolveStats, SolveStats), SimError> {
        let s0 = self.solve(rhs0, q0)?;
        let s1 = self.solve(rhs1, q1)?;
        Ok((s0, s1))
    }
    /// Sum of the lubricating pairs' stresslets (units of 6πη0 a³ γ̇0, not divided by the
    /// volume) for disturbance velocity `q` at shear rate `rate`: `−R_SU q + rate R_SE : Ê∞`.
    /// Pair blocks that count as contact stress (the dashpots) are not included, nor is the
    /// one-body stresslet (see [`crate::Config::one_body_stresslet`]).
    fn stresslet_sum(&self, q: &[Gen<S>], rate: f64) -> Matrix3<f64>;
    /// Counters of a sparse factorisation (symbolic analyses, factorisations, fill), for
    /// solvers that have one.
    fn factor_stats(&self) -> Option<crate::sparse_solve::FactorStats> {
        None
    }
    /// Forgets state carried from step to step beyond the guesses (the lagged factor), so
    /// that the next steps depend only on what a checkpoint stores.
    fn restart(&mut self) {}
    /// Where the next conjugate-gradient solves stop (relative residual); solvers without
    /// them ignore it.
    fn set_cg_tolerance(&mut self, _tolerance: f64) {}
}

/// One-body drag plus `Bᵀ D B` pair blocks, solved by conjugate gradients with a Jacobi
/// preconditioner (exact in one iteration when no pairs are present: the diagonal case).
pub struct DragSolver<S: Space> {
    radii: Vec<f64>,
    pairs: Vec<PairResistance<S>>,
    inv_diag: Vec<Gen<S>>,
    r: Vec<Gen<S>>,
    z: Vec<Gen<S>>,
    p: Vec<Gen<S>>,
    ap: Vec<Gen<S>>,
    /// Relative residual at which CG stops.
    pub tolerance: f64,
    /// Iteration cap (an error beyond it).
    pub max_iterations: usize,
}

impl<S: Space> Default for DragSolver<S> {
    fn default() -> Self {
        DragSolver {
            radii: Vec::new(),
            pairs: Vec::new(),
            inv_diag: Vec::new(),
            r: Vec::new(),
            z: Vec::new(),
            p: Vec::new(),
            ap: Vec::new(),
            tolerance: 1e-10,
            max_iterations: 20_000,
        }
    }
}

impl<S: Space> DragSolver<S> {
    /// A solver with the default tolerance.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Translational drag of a sphere of radius a (units 6πη0).
pub fn drag_translation(a: f64) -> f64 {
    a
}

/// Rotational drag of a sphere of radius a (units 6πη0): `(4/3) a³`.
pub fn drag_rotation(a: f64) -> f64 {
    4.0 / 3.0 * a * a * a
}

fn dot_all<S: Space>(a: &[Gen<S>], b: &[Gen<S>]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x.dot(y)).sum()
}

impl<S: Space> ResistanceSolver<S> for DragSolver<S> {
    fn name(&self) -> &'static str {
        "drag"
    }

    fn prepare(&mut self, problem: &HydroProblem<S>) -> Result<(), SimError> {
        let n = problem.radii.len();
        if !problem.tensor_pairs.is_empty() {
            return Err(SimError::Solve(
                "the drag solver takes dashpots of the B^T D B form only; lubrication tensor \
                 pairs need the sparse solver"
                    .into(),
            ));
        }
        self.radii.clear();
        self.radii.extend_from_slice(problem.radii);
        self.pairs.clear();
        self.pairs.extend_from_slice(problem.pairs);
        let mut diag: Vec<Gen<S>> = self
            .radii
            .iter()
            .map(|&a| Gen {
                v: S::splat(drag_translation(a)),
                w: S::ang_splat(drag_rotation(a)),
            })
            .collect();
        for p in &self.pairs {
            if p.i >= n || p.j >= n {
                return Err(SimError::Solve(format!(
                    "pair ({}, {}) out of range for {n} particles",
                    p.i, p.j
                )));
            }
            let tv = S::splat(p.tangential) + S::squares(p.n) * (p.normal - p.tangential);
            let rw = S::cross_squares(p.n) * p.tangential;
            diag[p.i].v += tv;
            diag[p.j].v += tv;
            diag[p.i].w += rw * (p.ai * p.ai);
            diag[p.j].w += rw * (p.aj * p.aj);
        }
        self.inv_diag = diag
            .into_iter()
            .map(|d| Gen {
                v: S::recip(d.v),
                w: S::ang_recip(d.w),
            })
            .collect();
        for buf in [&mut self.r, &mut self.z, &mut self.p, &mut self.ap] {
            buf.clear();
            buf.resize(n, Gen::zero());
        }
        Ok(())
    }

    fn apply(&self, q: &[Gen<S>], out: &mut [Gen<S>]) {
        for (k, (o, x)) in out.iter_mut().zip(q).enumerate() {
            let a = self.radii[k];
            o.v = x.v * drag_translation(a);
            o.w = x.w * drag_rotation(a);
        }
        for p in &self.pairs {
            let v = relative_velocity::<S>(p.n, p.ai, p.aj, &q[p.i], &q[p.j]);
            let f = p.force(v);
            scatter_pair::<S>(p.i, p.j, p.n, p.ai, p.aj, -f, out);
        }
    }

    fn add_rate_forces(&self, out: &mut [Gen<S>]) {
        for p in &self.pairs {
            let f = p.force(p.affine);
            scatter_pair::<S>(p.i, p.j, p.n, p.ai, p.aj, f, out);
        }
    }

    fn solve(&mut self, rhs: &[Gen<S>], q: &mut [Gen<S>]) -> Result<SolveStats, SimError> {
        let n = self.radii.len();
        if rhs.len() != n || q.len() != n {
            return Err(SimError::Solve(format!(
                "right-hand side has {} entries, solver was prepared for {n}",
                rhs.len()
            )));
        }
        let bnorm2 = dot_all(rhs, rhs);
        if bnorm2 == 0.0 {
            for x in q.iter_mut() {
                *x = Gen::zero();
            }
            return Ok(SolveStats::default());
        }
        if !bnorm2.is_finite() {
            return Err(SimError::Solve("non-finite forces".into()));
        }
        if !q.iter().all(|x| x.dot(x).is_finite()) {
            for x in q.iter_mut() {
                *x = Gen::zero();
            }
        }
        let tol2 = self.tolerance * self.tolerance * bnorm2;
        let mut r = std::mem::take(&mut self.r);
        let mut z = std::mem::take(&mut self.z);
        let mut p = std::mem::take(&mut self.p);
        let mut ap = std::mem::take(&mut self.ap);
        // Start from the guess in q (the previous step's solution): r = b − R q.
        self.apply(q, &mut ap);
        for ((rk, bk), ak) in r.iter_mut().zip(rhs).zip(&ap) {
            *rk = bk.axpy(-1.0, ak);
        }
        let precondition = |r: &[Gen<S>], z: &mut [Gen<S>], inv: &[Gen<S>]| {
            for ((zk, rk), dk) in z.iter_mut().zip(r).zip(inv) {
                zk.v = S::cwise(rk.v, dk.v);
                zk.w = S::ang_cwise(rk.w, dk.w);
            }
        };
        precondition(&r, &mut z, &self.inv_diag);
        p.copy_from_slice(&z);
        let mut rz = dot_all(&r, &z);
        let mut iterations = 0;
        let mut rr = dot_all(&r, &r);
        let result = loop {
            if rr <= tol2 {
                break Ok(());
            }
            if iterations >= self.max_iterations {
                break Err(SimError::Solve(format!(
                    "conjugate gradients did not converge in {iterations} iterations \
                     (relative residual {:.3e})",
                    (rr / bnorm2).sqrt()
                )));
            }
            iterations += 1;
            self.apply(&p, &mut ap);
            let pap = dot_all(&p, &ap);
            if pap.is_nan() || pap <= 0.0 {
                break Err(SimError::Solve(format!(
                    "resistance matrix not positive definite (pᵀRp = {pap})"
                )));
            }
            let alpha = rz / pap;
            for ((x, pk), (rk, apk)) in q.iter_mut().zip(&p).zip(r.iter_mut().zip(&ap)) {
                *x = x.axpy(alpha, pk);
                *rk = rk.axpy(-alpha, apk);
            }
            rr = dot_all(&r, &r);
            precondition(&r, &mut z, &self.inv_diag);
            let rz_new = dot_all(&r, &z);
            let beta = rz_new / rz;
            rz = rz_new;
            for (pk, zk) in p.iter_mut().zip(&z) {
                *pk = zk.axpy(beta, pk);
            }
        };
        self.r = r;
        self.z = z;
        self.p = p;
        self.ap = ap;
        result.map(|_| SolveStats {
            iterations,
            residual: (rr / bnorm2).sqrt(),
        })
    }

    fn stresslet_sum(&self, _q: &[Gen<S>], _rate: f64) -> Matrix3<f64> {
        // No pair carries a stresslet at this level.
        Matrix3::zeros()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{Dim2, Dim3};
    use nalgebra::{Vector2, Vector3};

    #[test]
    fn without_pairs_the_solve_is_the_diagonal_drag() {
        let mut s = DragSolver::<Dim3>::new();
        let radii = [1.0, 1.4];
        s.prepare(&HydroProblem {
            radii: &radii,
            pairs: &[],
            tensor_pairs: &[],
        })
        .unwrap();
        let rhs = vec![
            Gen::<Dim3> {
                v: Vector3::new(1.0, 2.0, 3.0),
                w: Vector3::new(0.0, 0.0, 4.0),
            },
            Gen::<Dim3> {
                v: Vector3::new(1.4, 0.0, 0.0),
                w: Vector3::new(0.0, 1.0, 0.0),
            },
        ];
        let mut q = vec![Gen::zero(); 2];
        let st = s.solve(&rhs, &mut q).unwrap();
        assert_eq!(st.iterations, 1);
        assert!((q[0].v - Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-14);
        assert!((q[0].w.z - 3.0).abs() < 1e-14);
        assert!((q[1].v.x - 1.0).abs() < 1e-14);
        assert!((q[1].w.y - 1.0 / (4.0 / 3.0 * 1.4f64.powi(3))).abs() < 1e-14);
    }

    #[test]
    fn pair_blocks_are_symmetric_and_the_solve_balances_forces() {
        // A small chain of dashpots; R must be symmetric (xᵀRy = yᵀRx) and R q = F after solve.
        let radii = [1.0, 1.4, 1.0];
        let n01 = Vector2::new(0.6, 0.8);
        let n12 = Vector2::new(-0.28, 0.96);
        let pairs = vec![
            PairResistance::<Dim2> {
                i: 0,
                j: 1,
                n: n01,
                ai: 1.0,
                aj: 1.4,
                normal: 30.0,
                tangential: 1.2,
                affine: Vector2::new(0.3, -0.1),
            },
            PairResistance::<Dim2> {
                i: 1,
                j: 2,
                n: n12,
                ai: 1.4,
                aj: 1.0,
                normal: 7.0,
                tangential: 2.0,
                affine: Vector2::new(-0.2, 0.5),
            },
        ];
        let mut s = DragSolver::<Dim2>::new();
        s.prepare(&HydroProblem {
            radii: &radii,
            pairs: &pairs,
            tensor_pairs: &[],
        })
        .unwrap();
        let x: Vec<Gen<Dim2>> = (0..3)
            .map(|k| Gen {
                v: Vector2::new(k as f64 - 0.7, 0.3 * k as f64),
                w: 0.2 - 0.4 * k as f64,
            })
            .collect();
        let y: Vec<Gen<Dim2>> = (0..3)
            .map(|k| Gen {
                v: Vector2::new(0.5, -(k as f64)),
                w: 1.0 + k as f64,
            })
            .collect();
        let mut rx = vec![Gen::zero(); 3];
        let mut ry = vec![Gen::zero(); 3];
        s.apply(&x, &mut rx);
        s.apply(&y, &mut ry);
        assert!((dot_all(&y, &rx) - dot_all(&x, &ry)).abs() < 1e-12);
        assert!(dot_all(&x, &rx) > 0.0);
        let mut f = vec![Gen::zero(); 3];
        s.add_rate_forces(&mut f);
        // Pair forces are internal: they add to zero.
        let total: Vector2<f64> = f.iter().map(|g| g.v).sum();
        assert!(total.norm() < 1e-14);
        let mut q = vec![Gen::zero(); 3];
        s.solve(&f, &mut q).unwrap();
        let mut rq = vec![Gen::zero(); 3];
        s.apply(&q, &mut rq);
        for k in 0..3 {
            assert!((rq[k].v - f[k].v).norm() < 1e-10);
            assert!((rq[k].w - f[k].w).abs() < 1e-10);
        }
    }
}
