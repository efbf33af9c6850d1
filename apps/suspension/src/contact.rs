//! Contacts: Cundall–Strack normal and tangential springs scaled by the mean radius, Coulomb
//! friction with the Critical Load Model, and the contact dashpot (apps/suspension/docs/model.md, contacts).
//!
//! Sign conventions: `n` is the unit vector from i to (the image of) j, `r = |r| n` the
//! centre separation; every force stored here is the force **on i** (j gets the opposite).
//! The relative surface velocity at the contact is
//! `v = (U_j − U_i) − (a_i Ω_i + a_j Ω_j) × n` (image velocity of j included).

use crate::config::{Config, FrictionBound};
use crate::space::{Gen, Space};

/// The contact law's parameters, resolved from the configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaw {
    /// Normal stiffness k_n (spring force `k_n ā δ`).
    pub kn: f64,
    /// Tangential stiffness k_t.
    pub kt: f64,
    /// Friction coefficient μ.
    pub mu: f64,
    /// Coulomb bound variant.
    pub bound: FrictionBound,
    /// Contact relaxation time t_r (see [`Config::relaxation_time`]).
    pub relaxation_time: f64,
    /// Whether the dashpot has its tangential part.
    pub tangential_dashpot: bool,
    /// Lubrication regularisation δ.
    pub delta: f64,
}

/// Critical load F0 in force units (the unit itself).
pub const CRITICAL_LOAD: f64 = 1.0;

impl ContactLaw {
    /// The law a configuration runs with.
    pub fn from_config(cfg: &Config) -> Self {
        let kn = cfg.kn_value();
        ContactLaw {
            kn,
            kt: cfg.kt_ratio * kn,
            mu: cfg.mu,
            bound: cfg.friction_bound,
            relaxation_time: cfg.relaxation_time,
            tangential_dashpot: cfg.tangential_dashpot,
            delta: cfg.delta,
        }
    }

    /// Normal dashpot coefficient for radii `ai, aj`: `4 k_n t_r`, or the squeeze lubrication
    /// frozen at contact, `X^A_11(ξ=0) = 2 a_i² a_j²/(a_i+a_j)³ / δ`, when t_r < 0.
    pub fn normal_dashpot(&self, ai: f64, aj: f64) -> f64 {
        if self.relaxation_time > 0.0 {
            4.0 * self.kn * self.relaxation_time
        } else if self.relaxation_time < 0.0 {
            2.0 * ai * ai * aj * aj / (ai + aj).powi(3) / self.delta
        } else {
            0.0
        }
    }

    /// Tangential dashpot coefficient: the shear lubrication at contact,
    /// `Y^A_11(ξ=0) = (4/15) a_i a_j (2a_i² + a_i a_j + 2a_j²)/(a_i+a_j)³ · log(1/δ)`.
    pub fn tangential_dashpot(&self, ai: f64, aj: f64) -> f64 {
        if !self.tangential_dashpot {
            return 0.0;
        }
        let l = (1.0 / self.delta).ln().max(0.0);
        4.0 / 15.0 * ai * aj * (2.0 * ai * ai + ai * aj + 2.0 * aj * aj) / (ai + aj).powi(3) * l
    }

    /// The dashpots that make a contact's springs implicit over a step `dt` (linearised
    /// backward Euler: the spring force at the end of the step is the one at its start plus
    /// `k ā dt` times the relative surface velocity): `(k_n ā dt, k_t ā dt)`, the tangential
    /// one only for a sticking frictional contact (a sliding one is held at the Coulomb bound).
    pub fn spring_dashpots<S: Space>(&self, c: &Contact<S>, dt: f64) -> (f64, f64) {
        let tangential = if c.frictional && !c.sliding {
            self.kt * c.abar * dt
        } else {
            0.0
        };
        (self.kn * c.abar * dt, tangential)
    }

    /// The Coulomb limit on the tangential spring force for spring normal force `fn_spring`.
    pub fn coulomb_limit(&self, fn_spring: f64) -> f64 {
        match self.bound {
            FrictionBound::FnMinusF0 => self.mu * (fn_spring - CRITICAL_LOAD).max(0.0),
            FrictionBound::Fn => self.mu * fn_spring.max(0.0),
        }
    }
}

/// The tangential stretch a contact carries from step to step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactMemory<S: Space> {
    /// First particle (i < j).
    pub i: u32,
    /// Second particle.
    pub j: u32,
    /// Accumulated tangential stretch ξ_t (j's surface relative to i's).
    pub stretch: S::Vector,
}

/// A contact evaluated at the current configuration.
#[derive(Clone, Copy, Debug)]
pub struct Contact<S: Space> {
    /// First particle.
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// Lattice shift of j's image seen from i.
    pub shift: [i32; 3],
    /// Separation vector from i to j's image.
    pub r: S::Vector,
    /// Unit normal from i to j.
    pub n: S::Vector,
    /// Overlap δ = a_i + a_j − |r| (> 0).
    pub overlap: f64,
    /// Mean radius ā.
    pub abar: f64,
    /// Radii.
    pub ai: f64,
    /// Radius of j.
    pub aj: f64,
    /// Spring normal force `k_n ā δ` (repulsive, ≥ 0).
    pub fn_spring: f64,
    /// Above the critical load: friction active.
    pub frictional: bool,
    /// On the Coulomb cone.
    pub sliding: bool,
    /// Tangential stretch after re-projection and the Coulomb bound.
    pub stretch: S::Vector,
    /// Tangential spring force on i, `k_t ā ξ_t`.
    pub ft_spring: S::Vector,
    /// Normal dashpot coefficient.
    pub gamma_n: f64,
    /// Tangential dashpot coefficient.
    pub gamma_t: f64,
    /// Relative surface velocity per unit shear rate of the imposed flow (affine part).
    pub affine: S::Vector,
}

/// Rotates a carried stretch into the plane normal to the new `n`, keeping its length.
pub fn reproject<S: Space>(stretch: S::Vector, n: S::Vector) -> S::Vector {
    let len = S::norm(stretch);
    if len == 0.0 {
        return stretch;
    }
    let t = stretch - n * S::dot(stretch, n);
    let tl = S::norm(t);
    if tl <= 1e-12 * len {
        S::zero()
    } else {
        t * (len / tl)
    }
}

/// The affine relative surface velocity per unit γ̇:
/// `c = r_y x̂ − (a_i + a_j) (Ω∞/γ̇) × n` (zero for a pair co-rotating with the fluid at contact).
pub fn affine_velocity<S: Space>(r: S::Vector, n: S::Vector, ai: f64, aj: f64) -> S::Vector {
    S::ex() * S::comp(r, 1) - S::ang_cross(S::vorticity_unit(), n) * (ai + aj)
}

/// Relative surface velocity `(u_j − u_i) − (a_i w_i + a_j w_j) × n` of disturbance motions.
pub fn relative_velocity<S: Space>(
    n: S::Vector,
    ai: f64,
    aj: f64,
    qi: &Gen<S>,
    qj: &Gen<S>,
) -> S::Vector {
    qj.v - qi.v - S::ang_cross(qi.w * ai + qj.w * aj, n)
}

impl ContactLaw {
    /// Evaluates a pair in contact: springs from the overlap and the carried stretch
    /// (re-projected), the critical load, the Coulomb bound, and the dashpot coefficients.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate<S: Space>(
        &self,
        i: usize,
        j: usize,
        shift: [i32; 3],
        r: S::Vector,
        dist: f64,
        ai: f64,
        aj: f64,
        carried: Option<S::Vector>,
    ) -> Contact<S> {
        let n = r * (1.0 / dist);
        let overlap = ai + aj - dist;
        let abar = 0.5 * (ai + aj);
        let fn_spring = self.kn * abar * overlap;
        // Critical Load Model: friction acts above the critical load — and only if there is
        // friction (μ = 0 leaves every contact frictionless, not "frictional with zero bound").
        let frictional = self.mu > 0.0 && fn_spring > CRITICAL_LOAD;
        let mut stretch = S::zero();
        let mut sliding = false;
        if frictional {
            stretch = reproject::<S>(carried.unwrap_or_else(S::zero), n);
            let limit = self.coulomb_limit(fn_spring);
            let ft = self.kt * abar * S::norm(stretch);
            if ft > limit {
                stretch = stretch * (limit / ft);
                sliding = true;
            }
        }
        Contact {
            i,
            j,
            shift,
            r,
            n,
            overlap,
            abar,
            ai,
            aj,
            fn_spring,
            frictional,
            sliding,
            stretch,
            ft_spring: stretch * (self.kt * abar),
            gamma_n: self.normal_dashpot(ai, aj),
            gamma_t: self.tangential_dashpot(ai, aj),
            affine: affine_velocity::<S>(r, n, ai, aj),
        }
    }
}

impl<S: Space> Contact<S> {
    /// Spring force on i: `−f_n n + f_t`.
    pub fn spring_force(&self) -> S::Vector {
        self.ft_spring - self.n * self.fn_spring
    }

    /// Dashpot force on i for relative surface velocity `v` (total, affine part included):
    /// `γ_n (n·v) n + γ_t (I − nn) v`.
    pub fn dashpot_force(&self, v: S::Vector) -> S::Vector {
        let vn = S::dot(self.n, v);
        let vt = v - self.n * vn;
        self.n * (self.gamma_n * vn) + vt * self.gamma_t
    }

    /// Tangential part of a relative velocity.
    pub fn tangential(&self, v: S::Vector) -> S::Vector {
        v - self.n * S::dot(self.n, v)
    }

    /// Adds a force `f` on i (and −f on j, with the torques `a n × f_t` on both) to `out`.
    pub fn scatter(&self, f: S::Vector, out: &mut [Gen<S>]) {
        let torque_unit = S::cross(self.n, f);
        out[self.i].v += f;
        out[self.j].v -= f;
        out[self.i].w += torque_unit * self.ai;
        out[self.j].w += torque_unit * self.aj;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{Dim2, Dim3};
    use nalgebra::{Vector2, Vector3};

    fn law() -> ContactLaw {
        ContactLaw {
            kn: 100.0,
            kt: 50.0,
            mu: 1.0,
            bound: FrictionBound::FnMinusF0,
            relaxation_time: 1e-3,
            tangential_dashpot: true,
            delta: 1e-3,
        }
    }

    #[test]
    fn spring_force_is_kn_abar_overlap_along_the_normal() {
        let c = law().evaluate::<Dim2>(0, 1, [0; 3], Vector2::new(1.95, 0.0), 1.95, 1.0, 1.0, None);
        assert!((c.overlap - 0.05).abs() < 1e-12);
        assert!((c.fn_spring - 100.0 * 1.0 * 0.05).abs() < 1e-12);
        let f = c.spring_force();
        assert!(
            (f.x + 5.0).abs() < 1e-12 && f.y == 0.0,
            "pushes i away from j: {f:?}"
        );
        assert!(c.frictional);
    }

    #[test]
    fn below_the_critical_load_there_is_no_tangential_force() {
        // f_n = 100 · 1.2 · 0.008 = 0.96 < 1.
        let r = Vector2::new(2.4 - 0.008, 0.0);
        let c =
            law().evaluate::<Dim2>(0, 1, [0; 3], r, r.x, 1.0, 1.4, Some(Vector2::new(0.0, 0.3)));
        assert!(!c.frictional);
        assert_eq!(c.ft_spring, Vector2::zeros());
    }

    #[test]
    fn without_friction_no_contact_is_frictional() {
        // Far above the critical load (f_n = 10), μ = 0: frictionless, not sliding.
        let l = ContactLaw { mu: 0.0, ..law() };
        let r = Vector2::new(1.9, 0.0);
        let c = l.evaluate::<Dim2>(0, 1, [0; 3], r, 1.9, 1.0, 1.0, Some(Vector2::new(0.0, 0.3)));
        assert!(c.fn_spring > CRITICAL_LOAD);
        assert!(!c.frictional && !c.sliding);
        assert_eq!(c.ft_spring, Vector2::zeros());
    }

    #[test]
    fn a_sliding_contact_sits_on_the_coulomb_cone() {
        for bound in [FrictionBound::FnMinusF0, FrictionBound::Fn] {
            let l = ContactLaw { bound, ..law() };
            let r = Vector3::new(0.0, 1.9, 0.0);
            let c = l.evaluate::<Dim3>(
                0,
                1,
                [0; 3],
                r,
                1.9,
                1.0,
                1.0,
                Some(Vector3::new(1.0, 0.0, 0.5)),
            );
            let fn_ = 100.0 * 0.1;
            let expect = match bound {
                FrictionBound::FnMinusF0 => fn_ - 1.0,
                FrictionBound::Fn => fn_,
            };
            assert!(c.sliding);
            assert!((c.ft_spring.norm() - expect).abs() < 1e-12);
            // Direction kept, in the tangent plane.
            assert!(c.ft_spring.dot(&c.n).abs() < 1e-12);
            assert!((c.ft_spring.x / c.ft_spring.z - 2.0).abs() < 1e-12);
        }
    }

    #[test]
    fn a_sticking_stretch_is_rotated_into_the_new_tangent_plane() {
        // The stretch was tangent for n = x̂; the pair rotated to n = (cos θ, sin θ).
        let th: f64 = 0.1;
        let r = Vector2::new(th.cos(), th.sin()) * 1.9;
        let carried = Vector2::new(0.0, 0.002);
        let c = law().evaluate::<Dim2>(0, 1, [0; 3], r, 1.9, 1.0, 1.0, Some(carried));
        assert!(!c.sliding);
        assert!(c.stretch.dot(&c.n).abs() < 1e-15);
        assert!((c.stretch.norm() - 0.002).abs() < 1e-15);
        assert!(c.stretch.y > 0.0 && c.stretch.x < 0.0);
    }

    #[test]
    fn co_rotation_with_the_fluid_is_not_sliding() {
        // Pair at contact rotating with Ω∞ = −γ̇/2 z: relative surface velocity of the rigid
        // rotation cancels the rotational part of the affine velocity.
        let n = Vector3::new(0.6, 0.8, 0.0);
        let r = n * 2.0;
        let c = affine_velocity::<Dim3>(r, n, 1.0, 1.0);
        // Affine c minus the strain part E·r must vanish at |r| = a_i + a_j.
        let e_r = Vector3::new(r.y / 2.0, r.x / 2.0, 0.0);
        assert!((c - e_r).norm() < 1e-15);
    }
}
