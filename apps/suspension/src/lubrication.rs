//! Near-field hydrodynamics of a pair of spheres: the leading singular terms of the two-sphere
//! resistance functions (Jeffrey & Onishi, J. Fluid Mech. 139, 1984; Jeffrey, Phys. Fluids A 4,
//! 1992; Kim & Karrila, *Microhydrodynamics*, ch. 11; the corrected forms of Townsend,
//! arXiv:1802.08226), regularised as in `apps/suspension/docs/model.md`.
//!
//! Everything here is a pure function of plain `nalgebra` types, so that any step loop (2D or 3D)
//! can use it; [`crate::sparse_solve`] assembles the blocks into the global matrix.
//!
//! # Conventions
//! * Units: resistances in units of 6πη0 with lengths in the small radius `a`, so the one-body
//!   Stokes drag is `a_i` (translation) and `(4/3) a_i³` (rotation).
//! * Pair `(i, j)`: unit normal `n` from i to j, reduced gap `ξ = 2h/(a_i + a_j)`,
//!   `λ = a_j / a_i`. The singular factors are `1/(ξ+δ)` (squeeze) and `L = ln(1/(ξ+δ))`
//!   (shear and rotation modes; 0 where negative), [`squeeze_factor`] and [`log_factor`].
//! * Scalars are stored as `[αβ]` arrays indexed `0 = (i,i)`, `1 = (i,j)`, `2 = (j,i)`,
//!   `3 = (j,j)`; they already carry the radius factors of Jeffrey & Onishi's normalisation
//!   (`3πη(a_α+a_β)` for A, `πη(a_α+a_β)²` for B, `πη(a_α+a_β)³` for C, divided by 6πη).
//! * Resistance sign (Kim & Karrila): `(F, T) = R (U, Ω)` are the force and torque the particles
//!   exert **on the fluid**; the hydrodynamic force on the particles is `−R (U − U∞, Ω − Ω∞)`
//!   plus the strain term of [`PairStresslet::strain_forces`].
//! * Tensor blocks: `A_αβ = X^A nn + Y^A (I − nn)`, `B_αβ = Y^B ε·n` (torque on α from the
//!   velocity of β; `(ε·n) v = −n × v`), `C_αβ = Y^C (I − nn)` (X^C has no singular term), and
//!   the force on α from the rotation of β is `B_βα^T`.
//! * 2D monolayer: the dofs are `(U_x, U_y, Ω_z)`, the restriction of the 3D blocks (n in the
//!   xy-plane).

use nalgebra::{Matrix3, Matrix6, SMatrix, Vector3};

/// The regularisation of the reduced gap in the singular factors (the model: δ = 10⁻³).
pub const DEFAULT_DELTA: f64 = 1e-3;

/// Pairs with reduced gap below this lubricate (the model's default ξ_max = 0.5).
pub const DEFAULT_XI_MAX: f64 = 0.5;

/// Which near-field modes a pair carries: the `normal` and `full` fidelity levels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LubricationLevel {
    /// Squeeze mode only (`X^A`, and `X^G`, `X^M` in the stress).
    Normal,
    /// Squeeze plus shear and rotation modes (`Y^A`, `Y^B`, `Y^C`; `Y^G`, `Y^H`, `Y^M`).
    Full,
}

impl LubricationLevel {
    /// Whether the tangential (log) modes are present.
    pub fn tangential(self) -> bool {
        matches!(self, LubricationLevel::Full)
    }
}

/// `1/(ξ+δ)`: the regularised squeeze singularity; ξ ≤ 0 is treated as contact (ξ = 0).
#[inline]
pub fn squeeze_factor(xi: f64, delta: f64) -> f64 {
    1.0 / (xi.max(0.0) + delta)
}

/// `ln(1/(ξ+δ))` where positive, else 0: the regularised log singularity; ξ ≤ 0 counts as 0.
#[inline]
pub fn log_factor(xi: f64, delta: f64) -> f64 {
    (-(xi.max(0.0) + delta).ln()).max(0.0)
}

/// The g-functions of the leading singular terms, as functions of `λ = a_2/a_1` (Jeffrey &
/// Onishi 1984 for A, B, C; Jeffrey 1992 for G, H, M; checked against Townsend 2018's
/// corrected list, whose `Y^C_12`, `Y^H_12`, `X^M_12`, `Y^M_12` differ from these only by
/// his `(1+λ)³/8` rescaling of the 12 functions).
pub mod g {
    /// `X^A_11`: `2λ²/(1+λ)³` (× 1/ξ).
    pub fn xa(l: f64) -> f64 {
        2.0 * l * l / (1.0 + l).powi(3)
    }
    /// `Y^A_11`: `(4/15) λ(2+λ+2λ²)/(1+λ)³` (× ln 1/ξ).
    pub fn ya(l: f64) -> f64 {
        4.0 / 15.0 * l * (2.0 + l + 2.0 * l * l) / (1.0 + l).powi(3)
    }
    /// `Y^B_11`: `−(1/5) λ(4+λ)/(1+λ)²` (× ln 1/ξ).
    pub fn yb(l: f64) -> f64 {
        -0.2 * l * (4.0 + l) / (1.0 + l).powi(2)
    }
    /// `Y^C_11`: `(2/5) λ/(1+λ)` (× ln 1/ξ).
    pub fn yc11(l: f64) -> f64 {
        0.4 * l / (1.0 + l)
    }
    /// `Y^C_12` (Jeffrey & Onishi's g4): `(4/5) λ²/(1+λ)⁴` (× ln 1/ξ).
    pub fn yc12(l: f64) -> f64 {
        0.8 * l * l / (1.0 + l).powi(4)
    }
    /// `X^G_11`: `3λ²/(1+λ)³` (× 1/ξ).
    pub fn xg(l: f64) -> f64 {
        3.0 * l * l / (1.0 + l).powi(3)
    }
    /// `Y^G_11`: `(1/10) λ(4−λ+7λ²)/(1+λ)³` (× ln 1/ξ).
    pub fn yg(l: f64) -> f64 {
        0.1 * l * (4.0 - l + 7.0 * l * l) / (1.0 + l).powi(3)
    }
    /// `Y^H_11`: `(1/10) λ(2−λ)/(1+λ)²` (× ln 1/ξ).
    pub fn yh11(l: f64) -> f64 {
        0.1 * l * (2.0 - l) / (1.0 + l).powi(2)
    }
    /// `Y^H_12` (Jeffrey's g5): `(1/20) λ²(1+7λ)/(1+λ)²` (× ln 1/ξ, with the `8/(1+λ)³` factor
    /// of Jeffrey's normalisation applied by the caller).
    pub fn yh12(l: f64) -> f64 {
        0.05 * l * l * (1.0 + 7.0 * l) / (1.0 + l).powi(2)
    }
    /// `X^M_11`: `(6/5) λ²/(1+λ)³` (× 1/ξ).
    pub fn xm11(l: f64) -> f64 {
        1.2 * l * l / (1.0 + l).powi(3)
    }
    /// `X^M_12` (Jeffrey's g4): `(6/5) λ³/(1+λ)³` (× 1/ξ, with the `8/(1+λ)³` factor).
    pub fn xm12(l: f64) -> f64 {
        1.2 * l * l * l / (1.0 + l).powi(3)
    }
    /// `Y^M_11`: `(6/25) λ(1−λ+4λ²)/(1+λ)³` (× ln 1/ξ).
    pub fn ym11(l: f64) -> f64 {
        0.24 * l * (1.0 - l + 4.0 * l * l) / (1.0 + l).powi(3)
    }
    /// `Y^M_12` (Jeffrey's g5): `(3/50) λ²(7−10λ+7λ²)/(1+λ)³` (× ln 1/ξ, with `8/(1+λ)³`).
    pub fn ym12(l: f64) -> f64 {
        0.06 * l * l * (7.0 - 10.0 * l + 7.0 * l * l) / (1.0 + l).powi(3)
    }
}

/// Index of the `(α, β)` scalar in the `[11, 12, 21, 22]` arrays (α, β ∈ {0 = i, 1 = j}).
#[inline]
pub fn idx(alpha: usize, beta: usize) -> usize {
    2 * alpha + beta
}

/// The pairwise resistance of two spheres: the near-field part of `R_FU` for the pair, as the
/// scalar coefficients of the tensor blocks (radius factors and singular factors included).
///
/// Build it with [`pair_resistance`] (lubrication) or [`contact_dashpot`] (ξ ≤ 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairResistance {
    /// Unit normal from i to j.
    pub n: Vector3<f64>,
    /// `X^A` (squeeze) coefficients `[11, 12, 21, 22]`.
    pub xa: [f64; 4],
    /// `Y^A` (tangential translation) coefficients.
    pub ya: [f64; 4],
    /// `Y^B` (torque from translation) coefficients.
    pub yb: [f64; 4],
    /// `Y^C` (rotation about an axis normal to n) coefficients.
    pub yc: [f64; 4],
}

/// Projection `I − nn`.
#[inline]
fn transverse(n: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::identity() - n * n.transpose()
}

/// `ε·n`, i.e. the matrix of `v ↦ −n × v`.
#[inline]
fn eps_n(n: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, n.z, -n.y, -n.z, 0.0, n.x, n.y, -n.x, 0.0)
}

impl PairResistance {
    /// The pair with every coefficient zero (no near-field coupling).
    pub fn zero(n: Vector3<f64>) -> Self {
        PairResistance {
            n,
            xa: [0.0; 4],
            ya: [0.0; 4],
            yb: [0.0; 4],
            yc: [0.0; 4],
        }
    }

    /// Adds a dashpot on the pair's relative surface velocity
    /// `v = (u_j − u_i) − (a_i ω_i + a_j ω_j) × n`: force `normal (n·v) n + tangential (I − nn) v`
    /// on i, its opposite on j, torques `a n × f` on both (the resistance `g JᵀJ` of that
    /// velocity map).
    pub fn add_surface_dashpot(&mut self, ai: f64, aj: f64, normal: f64, tangential: f64) {
        let t = tangential;
        for (k, sign) in [1.0, -1.0, -1.0, 1.0].into_iter().enumerate() {
            self.xa[k] += sign * normal;
            self.ya[k] += sign * t;
        }
        let yb = [-t * ai, t * ai, -t * aj, t * aj];
        let yc = [t * ai * ai, t * ai * aj, t * aj * ai, t * aj * aj];
        for k in 0..4 {
            self.yb[k] += yb[k];
            self.yc[k] += yc[k];
        }
    }

    /// `A_αβ`: force on α (on the fluid) per velocity of β.
    pub fn a_block(&self, alpha: usize, beta: usize) -> Matrix3<f64> {
        let k = idx(alpha, beta);
        let nn = self.n * self.n.transpose();
        nn * self.xa[k] + transverse(&self.n) * self.ya[k]
    }

    /// `B_αβ`: torque on α per velocity of β.
    pub fn b_block(&self, alpha: usize, beta: usize) -> Matrix3<f64> {
        eps_n(&self.n) * self.yb[idx(alpha, beta)]
    }

    /// `C_αβ`: torque on α per angular velocity of β.
    pub fn c_block(&self, alpha: usize, beta: usize) -> Matrix3<f64> {
        transverse(&self.n) * self.yc[idx(alpha, beta)]
    }

    /// The 6×6 block coupling `(F_α, T_α)` to `(U_β, Ω_β)`:
    /// `[[A_αβ, B_βαᵀ], [B_αβ, C_αβ]]`.
    pub fn block(&self, alpha: usize, beta: usize) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&self.a_block(alpha, beta));
        m.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&self.b_block(beta, alpha).transpose());
        m.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&self.b_block(alpha, beta));
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&self.c_block(alpha, beta));
        m
    }

    /// The 12×12 pair matrix, dofs ordered `[U_i, Ω_i, U_j, Ω_j]` (rows: `[F_i, T_i, F_j, T_j]`).
    pub fn matrix_3d(&self) -> SMatrix<f64, 12, 12> {
        let mut m = SMatrix::<f64, 12, 12>::zeros();
        for a in 0..2 {
            for b in 0..2 {
                m.fixed_view_mut::<6, 6>(6 * a, 6 * b)
                    .copy_from(&self.block(a, b));
            }
        }
        m
    }

    /// The 3×3 monolayer block coupling `(F_x, F_y, T_z)` of α to `(U_x, U_y, Ω_z)` of β.
    pub fn block_2d(&self, alpha: usize, beta: usize) -> Matrix3<f64> {
        let full = self.block(alpha, beta);
        const K: [usize; 3] = [0, 1, 5];
        Matrix3::from_fn(|r, c| full[(K[r], K[c])])
    }

    /// The 6×6 monolayer pair matrix, dofs `[U_xi, U_yi, Ω_zi, U_xj, U_yj, Ω_zj]`.
    pub fn matrix_2d(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        for a in 0..2 {
            for b in 0..2 {
                m.fixed_view_mut::<3, 3>(3 * a, 3 * b)
                    .copy_from(&self.block_2d(a, b));
            }
        }
        m
    }

    /// `R q` without forming matrices: returns `[F_i, T_i, F_j, T_j]` exerted on the fluid for
    /// velocities `u_i, w_i, u_j, w_j` (the hydrodynamic forces on the particles are minus these).
    pub fn resist(
        &self,
        ui: &Vector3<f64>,
        wi: &Vector3<f64>,
        uj: &Vector3<f64>,
        wj: &Vector3<f64>,
    ) -> [Vector3<f64>; 4] {
        let n = &self.n;
        let u = [ui, uj];
        let w = [wi, wj];
        let un = [n.dot(ui), n.dot(uj)];
        let ut = [ui - n * un[0], uj - n * un[1]];
        let wt = [wi - n * n.dot(wi), wj - n * n.dot(wj)];
        let nxu = [n.cross(u[0]), n.cross(u[1])];
        let nxw = [n.cross(w[0]), n.cross(w[1])];
        let mut out = [Vector3::zeros(); 4];
        for a in 0..2 {
            let mut f = Vector3::zeros();
            let mut t = Vector3::zeros();
            for b in 0..2 {
                let k = idx(a, b);
                f += n * (self.xa[k] * un[b]) + ut[b] * self.ya[k];
                // B_βαᵀ Ω_β = Y^B_βα n × Ω_β
                f += nxw[b] * self.yb[idx(b, a)];
                // B_αβ U_β = −Y^B_αβ n × U_β
                t += -nxu[b] * self.yb[k] + wt[b] * self.yc[k];
            }
            out[2 * a] = f;
            out[2 * a + 1] = t;
        }
        out
    }
}

/// The pair resistance with explicit singular factors: `squeeze` replaces `1/(ξ+δ)` and `log`
/// replaces `ln(1/(ξ+δ))`. This is the one place the coefficients are put together; lubrication
/// and the contact dashpots differ only in these two numbers.
pub fn pair_resistance_factors(
    ai: f64,
    aj: f64,
    n: Vector3<f64>,
    squeeze: f64,
    log: f64,
    level: LubricationLevel,
) -> PairResistance {
    let l = aj / ai;
    let il = ai / aj;
    let s = ai + aj;
    // Normalisations of Jeffrey & Onishi in units of 6πη: A (a_α+a_β)/2, B (a_α+a_β)²/6,
    // C (a_α+a_β)³/6; their asymptotic forms −½(1+λ)X^A_12 = g1/ξ, −¼(1+λ)²Y^B_12 = g ln,
    // X_21(λ) = X_12(λ), X_22(λ) = X_11(1/λ), Y^B_21(λ) = −Y^B_12(1/λ), Y^B_22(λ) = −Y^B_11(1/λ).
    let xa11 = ai * g::xa(l);
    let xa12 = 0.5 * s * (-2.0 / (1.0 + l)) * g::xa(l);
    let xa22 = aj * g::xa(il);
    let mut p = PairResistance::zero(n);
    p.xa = [
        xa11 * squeeze,
        xa12 * squeeze,
        xa12 * squeeze,
        xa22 * squeeze,
    ];
    if level.tangential() {
        let ya11 = ai * g::ya(l);
        let ya12 = 0.5 * s * (-2.0 / (1.0 + l)) * g::ya(l);
        let ya22 = aj * g::ya(il);
        p.ya = [ya11 * log, ya12 * log, ya12 * log, ya22 * log];
        let yb11 = 2.0 / 3.0 * ai * ai * g::yb(l);
        let yb12 = s * s / 6.0 * (-4.0 / (1.0 + l).powi(2)) * g::yb(l);
        let yb21 = s * s / 6.0 * (4.0 / (1.0 + il).powi(2)) * g::yb(il);
        let yb22 = -2.0 / 3.0 * aj * aj * g::yb(il);
        p.yb = [yb11 * log, yb12 * log, yb21 * log, yb22 * log];
        let yc11 = 4.0 / 3.0 * ai.powi(3) * g::yc11(l);
        let yc12 = s.powi(3) / 6.0 * g::yc12(l);
        let yc22 = 4.0 / 3.0 * aj.powi(3) * g::yc11(il);
        p.yc = [yc11 * log, yc12 * log, yc12 * log, yc22 * log];
    }
    p
}

/// The lubrication resistance of a pair at reduced gap `xi` with the default δ = 10⁻³
/// ([`DEFAULT_DELTA`]). ξ ≤ 0 is frozen at ξ = 0 (use [`contact_dashpot`] for the
/// relaxation-time dashpot of overlapping pairs).
pub fn pair_resistance(
    ai: f64,
    aj: f64,
    n: Vector3<f64>,
    xi: f64,
    level: LubricationLevel,
) -> PairResistance {
    pair_resistance_delta(ai, aj, n, xi, DEFAULT_DELTA, level)
}

/// [`pair_resistance`] with an explicit regularisation δ.
pub fn pair_resistance_delta(
    ai: f64,
    aj: f64,
    n: Vector3<f64>,
    xi: f64,
    delta: f64,
    level: LubricationLevel,
) -> PairResistance {
    pair_resistance_factors(
        ai,
        aj,
        n,
        squeeze_factor(xi, delta),
        log_factor(xi, delta),
        level,
    )
}

/// The resistance of an overlapping pair (ξ ≤ 0): the model's contact dashpot, which keeps the
/// lubrication tensor structure and resists the **total** relative velocity (affine part
/// included; its stress counts as contact stress).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DashpotModel {
    /// The reference code's default: normal factor `4 k_n t_r` in place of `1/(ξ+δ)` (for equal
    /// spheres the normal damping is then `k_n ā t_r`, a relaxation time t_r for the spring
    /// `k_n ā`), tangential factor `ln(1/δ)`.
    RelaxationTime {
        /// Normal stiffness k_n (spring force `k_n ā δ_n`).
        kn: f64,
        /// Relaxation time t_r (default 10⁻³).
        tr: f64,
    },
    /// Lubrication frozen at its ξ = 0 value: `1/δ` and `ln(1/δ)` (the reference code's
    /// `t_r < 0`).
    FrozenLubrication,
}

impl DashpotModel {
    /// The model the reference code uses for a relaxation time `tr`: frozen lubrication when
    /// `tr < 0`, else the relaxation-time dashpot.
    pub fn from_relaxation_time(kn: f64, tr: f64) -> Self {
        if tr < 0.0 {
            DashpotModel::FrozenLubrication
        } else {
            DashpotModel::RelaxationTime { kn, tr }
        }
    }

    /// `(normal, tangential)` factors replacing `1/(ξ+δ)` and `ln(1/(ξ+δ))`.
    pub fn factors(&self, delta: f64) -> (f64, f64) {
        let tangential = log_factor(0.0, delta);
        match *self {
            DashpotModel::RelaxationTime { kn, tr } => (4.0 * kn * tr, tangential),
            DashpotModel::FrozenLubrication => (squeeze_factor(0.0, delta), tangential),
        }
    }
}

/// The contact dashpot of an overlapping pair (see [`DashpotModel`]); `level` decides whether
/// it has the tangential modes.
pub fn contact_dashpot(
    ai: f64,
    aj: f64,
    n: Vector3<f64>,
    model: DashpotModel,
    delta: f64,
    level: LubricationLevel,
) -> PairResistance {
    let (s, l) = model.factors(delta);
    pair_resistance_factors(ai, aj, n, s, l, level)
}

/// The stresslet couplings of a lubricating pair (the near-field parts of `R_SU` and `R_SE`):
/// `G` (stresslet from translation; its transpose gives the force from the strain), `H`
/// (stresslet from rotation; transpose: torque from the strain) and `M` (stresslet from the
/// strain). Leading singular terms only: `X^G`, `X^M` with `1/(ξ+δ)`, `Y^G`, `Y^H`, `Y^M` with
/// `ln(1/(ξ+δ))`; `Z^M` has none.
///
/// Normalisation (units 6πη0): `G_αβ` carries `(a_α+a_β)²/6`, `H_αβ` `(a_α+a_β)³/6`, `M_αβ`
/// `(5/36)(a_α+a_β)³` (so that `X^M_11 = 1` is the isolated-sphere stresslet `(20/3)πη a³`).
/// These are the normalisations for which the singular parts satisfy the rigid-body and
/// affine-motion identities checked in the tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairStresslet {
    /// Unit normal from i to j.
    pub n: Vector3<f64>,
    /// `X^G` coefficients `[11, 12, 21, 22]` (α = stresslet's particle, β = velocity's).
    pub xg: [f64; 4],
    /// `Y^G` coefficients.
    pub yg: [f64; 4],
    /// `Y^H` coefficients.
    pub yh: [f64; 4],
    /// `X^M` coefficients.
    pub xm: [f64; 4],
    /// `Y^M` coefficients.
    pub ym: [f64; 4],
}

/// The stresslet couplings with explicit singular factors (see [`pair_resistance_factors`]).
pub fn pair_stresslet_factors(
    ai: f64,
    aj: f64,
    n: Vector3<f64>,
    squeeze: f64,
    log: f64,
    level: LubricationLevel,
) -> PairStresslet {
    let l = aj / ai;
    let il = ai / aj;
    let s = ai + aj;
    // G: X_21(λ) = −X_12(1/λ), X_22(λ) = −X_11(1/λ) (same for Y^G); asymptotic
    // −¼(1+λ)² X^G_12 = g1/ξ.
    let g_coef = |f: fn(f64) -> f64| {
        [
            2.0 / 3.0 * ai * ai * f(l),
            s * s / 6.0 * (-4.0 / (1.0 + l).powi(2)) * f(l),
            s * s / 6.0 * (4.0 / (1.0 + il).powi(2)) * f(il),
            -2.0 / 3.0 * aj * aj * f(il),
        ]
    };
    let scale = |c: [f64; 4], x: f64| c.map(|v| v * x);
    let mut st = PairStresslet {
        n,
        xg: scale(g_coef(g::xg), squeeze),
        yg: [0.0; 4],
        yh: [0.0; 4],
        xm: [0.0; 4],
        ym: [0.0; 4],
    };
    // M: symmetric, X_22(λ) = X_11(1/λ); X^M_12 with the 8/(1+λ)³ factor of Jeffrey 1992.
    let m11 = 10.0 / 9.0 * ai.powi(3);
    let m22 = 10.0 / 9.0 * aj.powi(3);
    let m12 = 5.0 / 36.0 * s.powi(3) * 8.0 / (1.0 + l).powi(3);
    let xm12 = m12 * g::xm12(l);
    st.xm = scale([m11 * g::xm11(l), xm12, xm12, m22 * g::xm11(il)], squeeze);
    if level.tangential() {
        st.yg = scale(g_coef(g::yg), log);
        // H: Y_21(λ) = Y_12(1/λ), Y_22(λ) = Y_11(1/λ).
        st.yh = scale(
            [
                4.0 / 3.0 * ai.powi(3) * g::yh11(l),
                s.powi(3) / 6.0 * 8.0 / (1.0 + l).powi(3) * g::yh12(l),
                s.powi(3) / 6.0 * 8.0 / (1.0 + il).powi(3) * g::yh12(il),
                4.0 / 3.0 * aj.powi(3) * g::yh11(il),
            ],
            log,
        );
        let ym12 = m12 * g::ym12(l);
        st.ym = scale([m11 * g::ym11(l), ym12, ym12, m22 * g::ym11(il)], log);
    }
    st
}

/// The stresslet couplings of a lubricating pair at reduced gap `xi` and regularisation δ.
pub fn pair_stresslet(
    ai: f64,
    aj: f64,
    n: Vector3<f64>,
    xi: f64,
    delta: f64,
    level: LubricationLevel,
) -> PairStresslet {
    pair_stresslet_factors(
        ai,
        aj,
        n,
        squeeze_factor(xi, delta),
        log_factor(xi, delta),
        level,
    )
}

/// `a ⊗ b + b ⊗ a`.
#[inline]
fn sym2(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    a * b.transpose() + b * a.transpose()
}

impl PairStresslet {
    /// `G_αβ · v`: `X^G (nn − I/3)(n·v) + Y^G (n ⊗ v⊥ + v⊥ ⊗ n)`.
    pub fn g_apply(&self, alpha: usize, beta: usize, v: &Vector3<f64>) -> Matrix3<f64> {
        let k = idx(alpha, beta);
        let n = &self.n;
        let vn = n.dot(v);
        let vt = v - n * vn;
        (n * n.transpose() - Matrix3::identity() / 3.0) * (self.xg[k] * vn)
            + sym2(n, &vt) * self.yg[k]
    }

    /// `H_αβ · ω`: `Y^H (n ⊗ (ω × n) + (ω × n) ⊗ n)`.
    pub fn h_apply(&self, alpha: usize, beta: usize, w: &Vector3<f64>) -> Matrix3<f64> {
        sym2(&self.n, &w.cross(&self.n)) * self.yh[idx(alpha, beta)]
    }

    /// `M_αβ : E` for a symmetric `E`: `(3/2) X^M (nn − I/3)(n·E·n − tr E/3)
    /// + Y^M (n ⊗ (E n)⊥ + (E n)⊥ ⊗ n)`.
    pub fn m_apply(&self, alpha: usize, beta: usize, e: &Matrix3<f64>) -> Matrix3<f64> {
        let k = idx(alpha, beta);
        let n = &self.n;
        let en = e * n;
        let nen = n.dot(&en);
        let ent = en - n * nen;
        (n * n.transpose() - Matrix3::identity() / 3.0)
            * (1.5 * self.xm[k] * (nen - e.trace() / 3.0))
            + sym2(n, &ent) * self.ym[k]
    }

    /// The near-field stresslets `[S_i, S_j]` (units 6πη0 a³ γ̇0, the particles' contribution to
    /// the bulk stress before dividing by the volume) for disturbance velocities
    /// `q = (U − U∞, Ω − Ω∞)` and strain rate `E∞`: `S_α = −Σ_β (G_αβ q_Uβ + H_αβ q_Ωβ)
    /// + Σ_β M_αβ : E∞`.
    pub fn stresslets(
        &self,
        qui: &Vector3<f64>,
        qwi: &Vector3<f64>,
        quj: &Vector3<f64>,
        qwj: &Vector3<f64>,
        e: &Matrix3<f64>,
    ) -> [Matrix3<f64>; 2] {
        let qu = [qui, quj];
        let qw = [qwi, qwj];
        let mut out = [Matrix3::zeros(); 2];
        for (a, s) in out.iter_mut().enumerate() {
            for b in 0..2 {
                *s -= self.g_apply(a, b, qu[b]) + self.h_apply(a, b, qw[b]);
                *s += self.m_apply(a, b, e);
            }
        }
        out
    }

    /// The forces and torques on the particles from the imposed strain, `G̃ : E∞` and `H̃ : E∞`
    /// (the transposes of the stresslet couplings, so that the grand resistance matrix stays
    /// symmetric): returns `[F_i, T_i, F_j, T_j]` for a symmetric, traceless `E`. The
    /// hydrodynamic force on the particles is `−R q + ` these.
    pub fn strain_forces(&self, e: &Matrix3<f64>) -> [Vector3<f64>; 4] {
        let n = &self.n;
        let en = e * n;
        let nen = n.dot(&en);
        let ent = en - n * nen;
        let nxen = n.cross(&en);
        let mut out = [Vector3::zeros(); 4];
        for a in 0..2 {
            let mut f = Vector3::zeros();
            let mut t = Vector3::zeros();
            for b in 0..2 {
                // (G̃_ab)_{k,ij} = (G_ba)_{ij,k}
                let k = idx(b, a);
                f += n * (self.xg[k] * nen) + ent * (2.0 * self.yg[k]);
                t += nxen * (2.0 * self.yh[k]);
            }
            out[2 * a] = f;
            out[2 * a + 1] = t;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gap_factors() {
        assert!((squeeze_factor(0.0, 1e-3) - 1000.0).abs() < 1e-9);
        assert!((squeeze_factor(-0.3, 1e-3) - 1000.0).abs() < 1e-9);
        assert!((log_factor(0.0, 1e-3) - 1000f64.ln()).abs() < 1e-12);
        assert_eq!(log_factor(1.5, 1e-3), 0.0);
    }

    #[test]
    fn a_surface_dashpot_resists_the_relative_surface_velocity() {
        // Force on i (minus the force on the fluid) must be gn (n·v) n + gt (I − nn) v with
        // v = (u_j − u_i) − (a_i ω_i + a_j ω_j) × n, on j its opposite, torques a n × f.
        let n = Vector3::new(0.3, -0.5, 0.8).normalize();
        let (ai, aj, gn, gt) = (1.0, 1.4, 7.0, 3.0);
        let mut p = PairResistance::zero(n);
        p.add_surface_dashpot(ai, aj, gn, gt);
        let ui = Vector3::new(0.2, 1.1, -0.4);
        let wi = Vector3::new(-0.7, 0.3, 0.5);
        let uj = Vector3::new(-1.0, 0.6, 0.9);
        let wj = Vector3::new(0.4, -0.8, 0.1);
        let v = (uj - ui) - (wi * ai + wj * aj).cross(&n);
        let vn = n.dot(&v);
        let f = n * (gn * vn) + (v - n * vn) * gt;
        let out = p.resist(&ui, &wi, &uj, &wj);
        let expected = [-f, -(n.cross(&f) * ai), f, -(n.cross(&f) * aj)];
        for (got, want) in out.iter().zip(&expected) {
            assert!((got - want).norm() < 1e-12, "{got:?} vs {want:?}");
        }
    }

    #[test]
    fn resist_matches_matrix() {
        let n = Vector3::new(0.36, 0.48, 0.8);
        let p = pair_resistance(1.0, 1.4, n, 0.03, LubricationLevel::Full);
        let q = nalgebra::SVector::<f64, 12>::from_fn(|k, _| (k as f64 * 0.7).sin());
        let rq = p.matrix_3d() * q;
        let v = |o: usize| Vector3::new(q[o], q[o + 1], q[o + 2]);
        let out = p.resist(&v(0), &v(3), &v(6), &v(9));
        for (b, o) in out.iter().enumerate() {
            for c in 0..3 {
                assert!((o[c] - rq[3 * b + c]).abs() < 1e-10);
            }
        }
    }
}
