//! Near-field hydrodynamics and the sparse resistance solve: exact identities of the pair
//! resistance (symmetry, rigid-body invariance, the textbook equal-sphere and sphere–plane
//! coefficients, the Reynolds squeeze force), the stresslet identities that tie G, H, M to
//! A, B, C, and the assembled sparse system (SPD, dissipation, residual, pattern reuse, the
//! two-sphere approach ODE).

use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, SymmetricEigen, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use suspension::lubrication::{
    contact_dashpot, log_factor, pair_resistance, pair_resistance_delta, pair_stresslet,
    squeeze_factor, DashpotModel, LubricationLevel, PairResistance, DEFAULT_DELTA,
};
use suspension::sparse_solve::{Method, PcgOptions, SolveError, SparseResistance};

const LEVELS: [LubricationLevel; 2] = [LubricationLevel::Normal, LubricationLevel::Full];
const RATIOS: [f64; 6] = [1.0, 1.4, 1.0 / 1.4, 0.5, 2.0, 4.0];
const GAPS: [f64; 5] = [0.0, 1e-4, 1e-2, 0.1, 0.45];

fn unit(rng: &mut impl Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 0.1 && n < 1.0 {
            return v / n;
        }
    }
}

fn unit_2d(rng: &mut impl Rng) -> Vector3<f64> {
    let t: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
    Vector3::new(t.cos(), t.sin(), 0.0)
}

fn rand_vec(rng: &mut impl Rng) -> Vector3<f64> {
    Vector3::new(
        rng.gen_range(-1.0..1.0),
        rng.gen_range(-1.0..1.0),
        rng.gen_range(-1.0..1.0),
    )
}

/// A random symmetric traceless strain-rate tensor.
fn rand_strain(rng: &mut impl Rng) -> Matrix3<f64> {
    let a = Matrix3::from_fn(|_, _| rng.gen_range(-1.0..1.0));
    let s = (a + a.transpose()) * 0.5;
    s - Matrix3::identity() * (s.trace() / 3.0)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

fn max_abs(v: &[Vector3<f64>]) -> f64 {
    v.iter().map(|x| x.amax()).fold(0.0, f64::max)
}

/// Every pair (radius 1 for i, λ for j), normal, gap and level used by the property tests.
fn cases() -> Vec<(f64, f64, Vector3<f64>, f64, LubricationLevel)> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut out = Vec::new();
    for &l in &RATIOS {
        for &xi in &GAPS {
            for &lev in &LEVELS {
                let ai = if l > 2.0 { 1.4 } else { 1.0 };
                out.push((ai, ai * l, unit(&mut rng), xi, lev));
            }
        }
    }
    out
}

#[test]
fn pair_matrices_are_symmetric_and_positive_semidefinite() {
    for (ai, aj, n, xi, lev) in cases() {
        let p = pair_resistance(ai, aj, n, xi, lev);
        let m = p.matrix_3d();
        let scale = m.amax();
        assert!(scale > 0.0);
        assert!(
            (m - m.transpose()).amax() <= 1e-14 * scale,
            "12x12 not symmetric: ai {ai} aj {aj} xi {xi} {lev:?}"
        );
        let ev = SymmetricEigen::new(DMatrix::from_column_slice(12, 12, m.as_slice())).eigenvalues;
        let min = ev.min();
        assert!(
            min >= -1e-12 * scale,
            "12x12 has eigenvalue {min} (max entry {scale}): ai {ai} aj {aj} xi {xi} {lev:?}"
        );
        // Rank: squeeze 1 (normal level); + 2 tangential directions × 2 modes (full).
        let rank = ev.iter().filter(|&&e| e > 1e-9 * scale).count();
        let expect = if lev == LubricationLevel::Full && log_factor(xi, DEFAULT_DELTA) > 0.0 {
            5
        } else {
            1
        };
        assert_eq!(rank, expect, "rank of the pair matrix: {ev:?}");

        let n2 = Vector3::new(n.x, n.y, 0.0).normalize();
        let m2 = pair_resistance(ai, aj, n2, xi, lev).matrix_2d();
        assert!((m2 - m2.transpose()).amax() <= 1e-14 * scale);
        let ev2 = SymmetricEigen::new(DMatrix::from_column_slice(6, 6, m2.as_slice())).eigenvalues;
        assert!(ev2.min() >= -1e-12 * scale, "6x6 eigenvalues {ev2:?}");
    }
}

#[test]
fn monolayer_matrix_is_the_in_plane_restriction() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let n = unit_2d(&mut rng);
    let p = pair_resistance(1.0, 1.4, n, 0.02, LubricationLevel::Full);
    let m3 = p.matrix_3d();
    let m2 = p.matrix_2d();
    let k = [0, 1, 5, 6, 7, 11];
    for r in 0..6 {
        for c in 0..6 {
            assert_eq!(m2[(r, c)], m3[(k[r], k[c])]);
        }
    }
    // In-plane motion produces no out-of-plane force or in-plane torque.
    let q = SMatrix::<f64, 12, 1>::from_fn(|i, _| {
        if k.contains(&i) {
            rng.gen_range(-1.0..1.0)
        } else {
            0.0
        }
    });
    let f = m3 * q;
    for i in [2, 3, 4, 8, 9, 10] {
        assert!(f[i].abs() < 1e-12 * f.amax(), "dof {i}: {}", f[i]);
    }
}

#[test]
fn equal_spheres_give_the_textbook_leading_coefficients() {
    // Jeffrey & Onishi / Kim & Karrila, λ = 1: X^A_11 = 1/(4ξ), Y^A_11 = (1/6) ln(1/ξ),
    // Y^B_11 = −(1/4) ln(1/ξ) (normalised by 4πηa²), Y^C_11 = (1/5) ln(1/ξ), Y^C_12 = (1/20)
    // ln(1/ξ) (normalised by 8πηa³). In units 6πη0 with radius a these carry a, (2/3)a²,
    // (4/3)a³.
    for a in [1.0, 1.4] {
        for xi in [1e-4, 1e-2, 0.2] {
            let d = DEFAULT_DELTA;
            let p = pair_resistance(a, a, Vector3::x(), xi, LubricationLevel::Full);
            let s = 1.0 / (xi + d);
            let l = (1.0 / (xi + d)).ln();
            assert!(close(p.xa[0], a * 0.25 * s, 1e-14));
            assert!(close(p.xa[1], -a * 0.25 * s, 1e-14));
            assert!(close(p.xa[3], a * 0.25 * s, 1e-14));
            assert!(close(p.ya[0], a * l / 6.0, 1e-14));
            assert!(close(p.ya[1], -a * l / 6.0, 1e-14));
            assert!(close(p.yb[0], 2.0 / 3.0 * a * a * (-0.25) * l, 1e-14));
            assert!(close(p.yb[1], -p.yb[0], 1e-14));
            assert!(close(p.yb[3], -p.yb[0], 1e-14));
            assert!(close(p.yc[0], 4.0 / 3.0 * a.powi(3) * 0.2 * l, 1e-14));
            assert!(close(p.yc[1], 4.0 / 3.0 * a.powi(3) * 0.05 * l, 1e-14));
            assert!(close(p.yc[3], p.yc[0], 1e-14));
        }
    }
}

#[test]
fn sphere_plane_limit_gives_the_wall_coefficients() {
    // λ → ∞: a sphere of radius a beside a plane (Brenner 1961; Goldman, Cox & Brenner 1967):
    // squeeze 6πηa (a/h); tangential translation (8/15) ln; torque–translation coupling
    // 8πηa² (1/10) ln; rotation 8πηa³ (2/5) ln — all as coefficients of ln(1/ξ).
    let a = 1.0;
    let l = 1e7;
    let n = Vector3::z();
    let p = pair_resistance(a, a * l, n, 0.0, LubricationLevel::Full);
    let h_eff = DEFAULT_DELTA * (a + a * l) / 2.0; // ξ + δ = 2h/(a_i+a_j)
    let lg = (1.0 / DEFAULT_DELTA).ln();
    assert!(close(p.xa[0], a * a / h_eff, 1e-5), "{}", p.xa[0]);
    assert!(close(p.ya[0] / lg, 8.0 / 15.0 * a, 1e-5));
    assert!(close(-p.yb[0] / lg * 6.0, 8.0 * a * a / 10.0, 1e-5));
    assert!(close(p.yc[0] / lg * 6.0, 8.0 * a.powi(3) * 2.0 / 5.0, 1e-5));
}

#[test]
fn squeeze_force_matches_reynolds_at_several_gaps_and_size_ratios() {
    // Reynolds lubrication: two spheres approaching at relative speed v across a gap h feel
    // F = 6πη a*² v / h with a* = a_i a_j/(a_i+a_j); regularised h → h + δ(a_i+a_j)/2.
    for &(ai, aj) in &[(1.0, 1.0), (1.0, 1.4), (1.4, 1.0), (1.0, 3.0), (2.0, 0.5)] {
        for &h in &[1e-4, 1e-3, 1e-2, 5e-2, 0.2] {
            let n = Vector3::new(0.6, 0.0, 0.8);
            let xi = 2.0 * h / (ai + aj);
            let v = 0.37;
            for lev in LEVELS {
                let p = pair_resistance(ai, aj, n, xi, lev);
                // i moves towards j at v/2, j towards i at v/2.
                let out = p.resist(
                    &(n * (v / 2.0)),
                    &Vector3::zeros(),
                    &(-n * (v / 2.0)),
                    &Vector3::zeros(),
                );
                let astar = ai * aj / (ai + aj);
                let expect = astar * astar * v / (h + DEFAULT_DELTA * (ai + aj) / 2.0);
                // Force on the fluid by i is +expect n: the fluid pushes i back.
                assert!(
                    close(out[0].dot(&n), expect, 1e-12),
                    "ai {ai} aj {aj} h {h}"
                );
                assert!(close(out[2].dot(&n), -expect, 1e-12));
                // A pure squeeze produces no tangential force and no torque.
                assert!((out[0] - n * out[0].dot(&n)).norm() < 1e-12 * expect);
                assert!(out[1].norm() < 1e-12 * expect && out[3].norm() < 1e-12 * expect);
            }
        }
    }
}

#[test]
fn rigid_translation_and_rotation_of_the_pair_cost_nothing() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for (ai, aj, n, xi, lev) in cases() {
        let p = pair_resistance(ai, aj, n, xi, lev);
        let scale = p.matrix_3d().amax();
        let u = rand_vec(&mut rng);
        let z = Vector3::zeros();
        let out = p.resist(&u, &z, &u, &z);
        assert!(max_abs(&out) < 1e-12 * scale, "translation: {out:?}");
        // Rigid rotation about an arbitrary point c, with the centres at contact distance (the
        // leading terms are exact there; at the true distance the residual is O(ξ ln ξ)).
        let w = rand_vec(&mut rng);
        let c = rand_vec(&mut rng);
        let xi_ = Vector3::zeros();
        let xj = n * (ai + aj);
        let out = p.resist(&w.cross(&(xi_ - c)), &w, &w.cross(&(xj - c)), &w);
        assert!(
            max_abs(&out) < 1e-11 * scale,
            "rotation ai {ai} aj {aj} xi {xi} {lev:?}: {out:?}"
        );
    }
}

#[test]
fn normal_level_has_no_tangential_modes() {
    let p = pair_resistance(1.0, 1.4, Vector3::y(), 0.01, LubricationLevel::Normal);
    assert_eq!(p.ya, [0.0; 4]);
    assert_eq!(p.yb, [0.0; 4]);
    assert_eq!(p.yc, [0.0; 4]);
    let s = pair_stresslet(
        1.0,
        1.4,
        Vector3::y(),
        0.01,
        DEFAULT_DELTA,
        LubricationLevel::Normal,
    );
    assert_eq!(s.yg, [0.0; 4]);
    assert_eq!(s.yh, [0.0; 4]);
    assert_eq!(s.ym, [0.0; 4]);
    assert!(s.xg[0] > 0.0 && s.xm[0] > 0.0);
}

#[test]
fn contact_dashpot_models() {
    // Relaxation-time dashpot: for equal spheres the normal damping is k_n ā t_r, so that
    // damping / spring stiffness (k_n ā) is t_r.
    let (kn, tr) = (53.0, 1e-3);
    for a in [1.0, 1.4] {
        let p = contact_dashpot(
            a,
            a,
            Vector3::x(),
            DashpotModel::RelaxationTime { kn, tr },
            DEFAULT_DELTA,
            LubricationLevel::Full,
        );
        let out = p.resist(
            &Vector3::x(),
            &Vector3::zeros(),
            &Vector3::zeros(),
            &Vector3::zeros(),
        );
        assert!(close(out[0].x / (kn * a), tr, 1e-14));
        // Tangential modes frozen at contact: ln(1/δ).
        let lub0 = pair_resistance(a, a, Vector3::x(), 0.0, LubricationLevel::Full);
        assert_eq!(p.ya, lub0.ya);
        assert_eq!(p.yc, lub0.yc);
    }
    // Frozen lubrication is the ξ = 0 lubrication; negative t_r selects it.
    assert_eq!(
        DashpotModel::from_relaxation_time(kn, -1.0),
        DashpotModel::FrozenLubrication
    );
    let frozen = contact_dashpot(
        1.0,
        1.4,
        Vector3::y(),
        DashpotModel::FrozenLubrication,
        DEFAULT_DELTA,
        LubricationLevel::Full,
    );
    assert_eq!(
        frozen,
        pair_resistance(1.0, 1.4, Vector3::y(), 0.0, LubricationLevel::Full)
    );
    assert!(close(squeeze_factor(0.0, DEFAULT_DELTA), 1e3, 1e-14));
}

#[test]
fn strain_forces_are_the_transpose_of_the_stresslet_couplings() {
    // Symmetric grand resistance: E : (G q_U + H q_Ω) summed over the pair equals
    // q · (G̃ : E, H̃ : E).
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for (ai, aj, n, xi, lev) in cases() {
        let s = pair_stresslet(ai, aj, n, xi, DEFAULT_DELTA, lev);
        let e = rand_strain(&mut rng);
        let q: Vec<Vector3<f64>> = (0..4).map(|_| rand_vec(&mut rng)).collect();
        let st = s.stresslets(&q[0], &q[1], &q[2], &q[3], &Matrix3::zeros());
        let lhs: f64 = -(st[0] + st[1]).dot(&e);
        let f = s.strain_forces(&e);
        let rhs: f64 = (0..4).map(|k| q[k].dot(&f[k])).sum();
        assert!(close(lhs, rhs, 1e-12), "{lhs} vs {rhs}");
    }
}

#[test]
fn strain_forces_cancel_the_affine_motion_of_fixed_spheres() {
    // Spheres held fixed in a pure strain feel no singular force: R·(E x) + G̃ : E = 0 in the
    // leading terms (centres at contact distance). This ties X^G, Y^G, Y^H to X^A, Y^A, Y^B.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for (ai, aj, n, xi, lev) in cases() {
        let p = pair_resistance(ai, aj, n, xi, lev);
        let s = pair_stresslet(ai, aj, n, xi, DEFAULT_DELTA, lev);
        let e = rand_strain(&mut rng);
        let x0 = rand_vec(&mut rng);
        let xj = x0 + n * (ai + aj);
        let z = Vector3::zeros();
        let r = p.resist(&(e * x0), &z, &(e * xj), &z);
        let f = s.strain_forces(&e);
        let scale = max_abs(&f).max(max_abs(&r));
        for k in 0..4 {
            assert!(
                (r[k] + f[k]).amax() < 1e-11 * scale,
                "k {k} ai {ai} aj {aj} xi {xi} {lev:?}: {:?} vs {:?}",
                r[k],
                f[k]
            );
        }
    }
}

#[test]
fn stresslets_vanish_for_rigid_motions_and_fixed_spheres_in_strain() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for (ai, aj, n, xi, lev) in cases() {
        let s = pair_stresslet(ai, aj, n, xi, DEFAULT_DELTA, lev);
        let scale = s.xg.iter().chain(&s.xm).fold(0.0f64, |m, v| m.max(v.abs()));
        let z = Vector3::zeros();
        let zero = Matrix3::zeros();
        let u = rand_vec(&mut rng);
        let st = s.stresslets(&u, &z, &u, &z, &zero);
        assert!(st[0].amax().max(st[1].amax()) < 1e-12 * scale);
        let (w, c) = (rand_vec(&mut rng), rand_vec(&mut rng));
        let xj = n * (ai + aj);
        let st = s.stresslets(&w.cross(&(-c)), &w, &w.cross(&(xj - c)), &w, &zero);
        assert!(
            st[0].amax().max(st[1].amax()) < 1e-11 * scale,
            "rotation ai {ai} aj {aj} {lev:?}: {st:?}"
        );
        // Fixed spheres in a strain: q = −E x, no singular stresslet (ties M to G).
        let e = rand_strain(&mut rng);
        let x0 = rand_vec(&mut rng);
        let st = s.stresslets(&(-(e * x0)), &z, &(-(e * (x0 + xj))), &z, &e);
        assert!(
            st[0].amax().max(st[1].amax()) < 1e-11 * scale,
            "strain ai {ai} aj {aj} {lev:?}: {st:?}"
        );
    }
}

#[test]
fn pair_stresslet_is_the_force_dipole() {
    // The singular tractions act at the gap, so the pair's total stresslet is the traceless
    // part of sym(r_ij ⊗ F_i) with F_i the hydrodynamic force on i (the model's contact-stress
    // convention), for any velocities and strain.
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for (ai, aj, n, xi, lev) in cases() {
        let p = pair_resistance(ai, aj, n, xi, lev);
        let s = pair_stresslet(ai, aj, n, xi, DEFAULT_DELTA, lev);
        let e = rand_strain(&mut rng);
        let q: Vec<Vector3<f64>> = (0..4).map(|_| rand_vec(&mut rng)).collect();
        let st = s.stresslets(&q[0], &q[1], &q[2], &q[3], &e);
        let total = st[0] + st[1];
        let r = p.resist(&q[0], &q[1], &q[2], &q[3]);
        let fe = s.strain_forces(&e);
        let fi = -r[0] + fe[0];
        let fj = -r[2] + fe[2];
        assert!((fi + fj).amax() < 1e-11 * fi.amax().max(1.0));
        let rij = n * (ai + aj);
        let d = (rij * fi.transpose() + fi * rij.transpose()) * 0.5;
        let d = d - Matrix3::identity() * (d.trace() / 3.0);
        let scale = d.amax().max(total.amax());
        assert!(
            (total - d).amax() < 1e-11 * scale,
            "ai {ai} aj {aj} xi {xi} {lev:?}: {total} vs {d}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The assembled sparse system.

/// A random dense configuration (periodic-free): particles on a jittered lattice with radii 1
/// and 1.4, pairs with ξ < 0.5 lubricating and overlapping pairs dashpotted.
struct Config {
    radii: Vec<f64>,
    pairs: Vec<(usize, usize, PairResistance)>,
}

fn random_config(n: usize, dim: usize, seed: u64, level: LubricationLevel) -> Config {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let radii: Vec<f64> = (0..n)
        .map(|_| if rng.gen_bool(0.5) { 1.0 } else { 1.4 })
        .collect();
    let side = (n as f64).powf(1.0 / dim as f64).ceil() as usize;
    let spacing = 2.5;
    let pos: Vec<Vector3<f64>> = (0..n)
        .map(|k| {
            let ix = k % side;
            let iy = (k / side) % side;
            let iz = if dim == 3 { k / (side * side) } else { 0 };
            let mut p = Vector3::new(ix as f64, iy as f64, iz as f64) * spacing;
            p.x += rng.gen_range(-0.35..0.35);
            p.y += rng.gen_range(-0.35..0.35);
            if dim == 3 {
                p.z += rng.gen_range(-0.35..0.35);
            }
            p
        })
        .collect();
    let mut pairs = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let r = pos[j] - pos[i];
            let dist = r.norm();
            let xi = 2.0 * (dist - radii[i] - radii[j]) / (radii[i] + radii[j]);
            let nv = r / dist;
            if xi <= 0.0 {
                let model = DashpotModel::RelaxationTime {
                    kn: 100.0,
                    tr: 1e-3,
                };
                pairs.push((
                    i,
                    j,
                    contact_dashpot(radii[i], radii[j], nv, model, DEFAULT_DELTA, level),
                ));
            } else if xi < 0.5 {
                pairs.push((i, j, pair_resistance(radii[i], radii[j], nv, xi, level)));
            }
        }
    }
    Config { radii, pairs }
}

fn assemble(c: &Config, dim: usize) -> SparseResistance {
    let d = if dim == 2 { 3 } else { 6 };
    let mut m = SparseResistance::new(c.radii.len(), d).unwrap();
    m.add_drag(&c.radii).unwrap();
    for (i, j, p) in &c.pairs {
        // Alternate the order of the pair to exercise both triangles.
        if (i + j) % 2 == 0 {
            m.add_pair(*i, *j, p).unwrap();
        } else {
            let swapped = PairResistance {
                n: -p.n,
                xa: [p.xa[3], p.xa[2], p.xa[1], p.xa[0]],
                ya: [p.ya[3], p.ya[2], p.ya[1], p.ya[0]],
                // ε·n flips with n: Y^B changes sign under the exchange.
                yb: [-p.yb[3], -p.yb[2], -p.yb[1], -p.yb[0]],
                yc: [p.yc[3], p.yc[2], p.yc[1], p.yc[0]],
            };
            m.add_pair(*j, *i, &swapped).unwrap();
        }
    }
    m
}

/// The dense oracle: drag + each pair matrix scattered.
fn dense_oracle(c: &Config, dim: usize) -> DMatrix<f64> {
    let d = if dim == 2 { 3 } else { 6 };
    let nd = c.radii.len() * d;
    let mut m = DMatrix::zeros(nd, nd);
    for (i, &a) in c.radii.iter().enumerate() {
        for k in 0..d {
            let rot = if d == 3 { k == 2 } else { k >= 3 };
            m[(i * d + k, i * d + k)] = if rot { 4.0 / 3.0 * a * a * a } else { a };
        }
    }
    for (i, j, p) in &c.pairs {
        let pm = DMatrix::from_column_slice(
            2 * d,
            2 * d,
            if d == 6 {
                p.matrix_3d().as_slice().to_vec()
            } else {
                p.matrix_2d().as_slice().to_vec()
            }
            .as_slice(),
        );
        let idx = |k: usize| if k < d { i * d + k } else { j * d + k - d };
        for r in 0..2 * d {
            for s in 0..2 * d {
                m[(idx(r), idx(s))] += pm[(r, s)];
            }
        }
    }
    m
}

#[test]
fn swapping_the_pair_order_describes_the_same_pair() {
    let p = pair_resistance(
        1.0,
        1.4,
        Vector3::new(0.0, 0.6, 0.8),
        0.03,
        LubricationLevel::Full,
    );
    let q = pair_resistance(
        1.4,
        1.0,
        -Vector3::new(0.0, 0.6, 0.8),
        0.03,
        LubricationLevel::Full,
    );
    let (mp, mq) = (p.matrix_3d(), q.matrix_3d());
    for r in 0..12 {
        for c in 0..12 {
            let (rr, cc) = ((r + 6) % 12, (c + 6) % 12);
            assert!((mp[(r, c)] - mq[(rr, cc)]).abs() < 1e-12 * mp.amax());
        }
    }
}

#[test]
fn assembled_matrix_is_symmetric_positive_definite_and_matches_the_oracle() {
    for (dim, n, seed) in [(2, 16, 1), (2, 25, 2), (3, 8, 3), (3, 27, 4)] {
        for lev in LEVELS {
            let c = random_config(n, dim, seed, lev);
            assert!(c.pairs.len() > n / 2, "too few pairs: {}", c.pairs.len());
            let m = assemble(&c, dim);
            let dense = m.to_dense();
            let oracle = dense_oracle(&c, dim);
            let scale = oracle.amax();
            assert!((&dense - &oracle).amax() < 1e-12 * scale);
            assert!((&dense - dense.transpose()).amax() < 1e-13 * scale);
            let ev = SymmetricEigen::new(dense.clone()).eigenvalues;
            assert!(
                ev.min() > 0.0,
                "dim {dim} n {n}: min eigenvalue {}",
                ev.min()
            );
            // apply == dense product; dissipation ≥ 0 for random velocities.
            let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
            for _ in 0..5 {
                let x: Vec<f64> = (0..m.dofs()).map(|_| rng.gen_range(-1.0..1.0)).collect();
                let mut y = vec![0.0; m.dofs()];
                m.apply(&x, &mut y).unwrap();
                let yd = &dense * DVector::from_column_slice(&x);
                for k in 0..m.dofs() {
                    assert!((y[k] - yd[k]).abs() < 1e-11 * scale);
                }
                assert!(m.dissipation(&x).unwrap() >= 0.0);
            }
        }
    }
}

fn relative_residual(m: &SparseResistance, x: &[f64], b: &[f64]) -> f64 {
    let mut y = vec![0.0; b.len()];
    m.apply(x, &mut y).unwrap();
    let r: f64 = y
        .iter()
        .zip(b)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    r / b.iter().map(|v| v * v).sum::<f64>().sqrt()
}

#[test]
fn cholesky_solve_balances_forces_to_1e_10() {
    for (dim, n, seed) in [(2, 30, 5), (3, 27, 6)] {
        let c = random_config(n, dim, seed, LubricationLevel::Full);
        let mut m = assemble(&c, dim);
        m.factor().unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let b1: Vec<f64> = (0..m.dofs()).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let b2: Vec<f64> = (0..m.dofs()).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let mut x = b1.clone();
        m.solve(&mut x).unwrap();
        assert!(relative_residual(&m, &x, &b1) < 1e-10);
        // Two right-hand sides with one factorisation.
        let mut both = b1.clone();
        both.extend_from_slice(&b2);
        m.solve_multi(&mut both, 2).unwrap();
        let nd = m.dofs();
        assert!(relative_residual(&m, &both[..nd], &b1) < 1e-10);
        assert!(relative_residual(&m, &both[nd..], &b2) < 1e-10);
        for k in 0..nd {
            assert!((both[k] - x[k]).abs() < 1e-12 * (1.0 + x[k].abs()));
        }
        // PCG agrees.
        let mut xc = vec![0.0; nd];
        let info = m
            .solve_with(
                Method::Pcg(PcgOptions {
                    tolerance: 1e-12,
                    max_iterations: 5000,
                }),
                &b1,
                &mut xc,
            )
            .unwrap();
        assert!(info.iterations > 0 && info.residual < 1e-12);
        let err = x
            .iter()
            .zip(&xc)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let xmax = x.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(err < 1e-8 * xmax, "cg vs cholesky: {err}");
    }
}

/// An iterative solution `x` agrees with the direct one to 10⁻⁹ of its largest entry.
fn assert_near_direct(direct: &[f64], x: &[f64], what: &str) {
    let xmax = direct.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let err = direct
        .iter()
        .zip(x)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-9 * xmax, "{what}: {err:e}");
}

#[test]
fn an_earlier_factor_preconditions_cg_on_a_changed_matrix() {
    for (dim, n, seed) in [(2, 30, 5), (3, 27, 6)] {
        let c = random_config(n, dim, seed, LubricationLevel::Full);
        let mut m = assemble(&c, dim);
        let nd = m.dofs();
        let mut x = vec![0.0; 2 * nd];
        let opts = PcgOptions {
            tolerance: 1e-12,
            max_iterations: 200,
        };
        assert!(
            matches!(
                m.pcg_with_factor(&vec![1.0; 2 * nd], &mut x, 2, &opts),
                Err(SolveError::NotFactored)
            ),
            "no factor yet"
        );
        m.factor().unwrap();
        // A later step: the gaps moved, so every lubrication value changed, and one pair
        // left the lubrication range (a pattern the factor has never seen a change of).
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
        let mut later = Config {
            radii: c.radii.clone(),
            pairs: c.pairs[1..].to_vec(),
        };
        for (_, _, p) in later.pairs.iter_mut() {
            // A positive multiple of a pair's resistance is a valid (PSD) resistance.
            let f = rng.gen_range(0.7..1.4);
            for c in [&mut p.xa, &mut p.ya, &mut p.yb, &mut p.yc] {
                c.iter_mut().for_each(|v| *v *= f);
            }
        }
        let mut m2 = assemble(&later, dim);
        // The later values go into the matrix that holds the old factor.
        m.clear();
        m.add_drag(&later.radii).unwrap();
        for (i, j, p) in &later.pairs {
            m.add_pair(*i, *j, p).unwrap();
        }
        assert!(m.has_factor(), "the old factor is kept while values change");
        let b: Vec<f64> = (0..2 * nd).map(|_| rng.gen_range(-1.0..1.0)).collect();
        // A zero column has the zero solution whatever the guess.
        let mut b0 = b.clone();
        b0[nd..].iter_mut().for_each(|v| *v = 0.0);
        x.iter_mut().for_each(|v| *v = 0.3);
        let info = m.pcg_with_factor(&b0, &mut x, 2, &opts).unwrap();
        assert!(x[nd..].iter().all(|&v| v == 0.0));
        assert!(info.residual < 1e-12, "{info:?}");
        x.iter_mut().for_each(|v| *v = 0.0);
        let info = m.pcg_with_factor(&b, &mut x, 2, &opts).unwrap();
        assert!(info.residual < 1e-12, "{info:?}");
        assert!(
            info.iterations > 1,
            "the matrix changed: the old factor is not exact"
        );
        for k in 0..2 {
            let col = k * nd..(k + 1) * nd;
            assert!(relative_residual(&m, &x[col.clone()], &b[col.clone()]) < 1e-11);
            // Against a direct solve of the new matrix.
            let mut direct = b[col.clone()].to_vec();
            m2.factor().unwrap();
            m2.solve(&mut direct).unwrap();
            assert_near_direct(&direct, &x[col], &format!("{dim}D column {k}"));
        }
        // With the factor of the very matrix, CG is exact in one iteration.
        m.factor().unwrap();
        x.iter_mut().for_each(|v| *v = 0.0);
        let info = m.pcg_with_factor(&b, &mut x, 2, &opts).unwrap();
        assert!(info.iterations <= 2, "{info:?}");
    }
}

#[test]
fn the_strong_part_is_positive_definite_and_preconditions_cg_to_the_direct_answer() {
    for (dim, n, seed) in [(2, 30, 5), (3, 27, 6)] {
        let c = random_config(n, dim, seed, LubricationLevel::Full);
        let mut m = assemble(&c, dim);
        let nd = m.dofs();
        let mut strong = SparseResistance::new(1, 2).unwrap();
        // keep = 0 keeps every block: the strong part is the matrix itself.
        m.strong_part_into(0.0, &mut strong);
        assert_eq!(strong.to_dense(), m.to_dense());
        m.strong_part_into(0.5, &mut strong);
        assert!(
            strong.pair_blocks() < m.pair_blocks() && strong.pair_blocks() > 0,
            "{dim}D: {} of {} blocks kept",
            strong.pair_blocks(),
            m.pair_blocks()
        );
        // Same diagonal blocks, and positive definite (its Cholesky succeeds; the dense
        // eigenvalues agree).
        let (full, part) = (m.to_dense(), strong.to_dense());
        for k in 0..nd {
            assert_eq!(full[(k, k)], part[(k, k)]);
        }
        assert!(part.clone().symmetric_eigenvalues().min() > 0.0);
        // Fewer couplings fill in less.
        let (whole_fill, strong_fill) = (m.fill_ratio().unwrap(), strong.fill_ratio().unwrap());
        assert!(
            whole_fill > strong_fill && strong_fill >= 1.0,
            "{dim}D fill: whole {whole_fill}, strong {strong_fill}"
        );
        let mut x = vec![0.0; 2 * nd];
        let opts = PcgOptions {
            tolerance: 1e-12,
            max_iterations: 500,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let b: Vec<f64> = (0..2 * nd).map(|_| rng.gen_range(-1.0..1.0)).collect();
        assert!(matches!(
            m.pcg_preconditioned_by(&mut strong, &b, &mut x, 2, &opts),
            Err(SolveError::NotFactored)
        ));
        strong.factor().unwrap();
        let info = m
            .pcg_preconditioned_by(&mut strong, &b, &mut x, 2, &opts)
            .unwrap();
        assert!(info.iterations > 1 && info.residual < 1e-12, "{info:?}");
        m.factor().unwrap();
        for k in 0..2 {
            let col = k * nd..(k + 1) * nd;
            let mut direct = b[col.clone()].to_vec();
            m.solve(&mut direct).unwrap();
            assert_near_direct(&direct, &x[col], &format!("{dim}D column {k}"));
        }
    }
}

#[test]
fn symbolic_analysis_is_reused_while_the_pattern_is_unchanged() {
    let c = random_config(20, 2, 8, LubricationLevel::Full);
    let mut m = assemble(&c, 2);
    let s1 = m.factor().unwrap();
    assert_eq!((s1.symbolic, s1.numeric, s1.reused_symbolic), (1, 1, false));
    // Same pairs, new values (a later step): reused.
    m.clear();
    m.add_drag(&c.radii).unwrap();
    for (i, j, p) in &c.pairs {
        let mut q = *p;
        q.xa.iter_mut().for_each(|v| *v *= 2.0);
        m.add_pair(*i, *j, &q).unwrap();
    }
    let s2 = m.factor().unwrap();
    assert_eq!((s2.symbolic, s2.numeric, s2.reused_symbolic), (1, 2, true));
    let b: Vec<f64> = (0..m.dofs()).map(|k| (k as f64).sin()).collect();
    let mut x = b.clone();
    m.solve(&mut x).unwrap();
    assert!(relative_residual(&m, &x, &b) < 1e-10);
    // A pattern-only pair (Verlet superset) changes the pattern once, then it is kept.
    let extra = (0..20)
        .flat_map(|i| (i + 1..20).map(move |j| (i, j)))
        .find(|&(i, j)| !c.pairs.iter().any(|(a, b, _)| (*a, *b) == (i, j)))
        .unwrap();
    m.add_pair_pattern(extra.0, extra.1).unwrap();
    let s3 = m.factor().unwrap();
    assert_eq!((s3.symbolic, s3.reused_symbolic), (2, false));
    let mut x3 = b.clone();
    m.solve(&mut x3).unwrap();
    for k in 0..x.len() {
        assert!(
            (x3[k] - x[k]).abs() < 1e-12 * (1.0 + x[k].abs()),
            "structural zero changed x"
        );
    }
    m.clear();
    m.add_drag(&c.radii).unwrap();
    m.add_pair_pattern(extra.0, extra.1).unwrap();
    for (i, j, p) in c.pairs.iter().rev() {
        m.add_pair(*i, *j, p).unwrap();
    }
    let s4 = m.factor().unwrap();
    assert_eq!((s4.symbolic, s4.reused_symbolic), (2, true));
}

#[test]
fn errors_are_values_not_panics() {
    let mut m = SparseResistance::new(3, 3).unwrap();
    assert!(matches!(
        SparseResistance::new(3, 4),
        Err(SolveError::Dofs(4))
    ));
    assert!(matches!(
        m.add_diagonal_entries(3, &[1.0; 3]),
        Err(SolveError::OutOfRange { index: 3, .. })
    ));
    assert!(matches!(
        m.add_pair_block(1, 1, &[0.0; 36]),
        Err(SolveError::SelfPair { index: 1 })
    ));
    assert!(matches!(
        m.add_pair_block(0, 1, &[0.0; 35]),
        Err(SolveError::Size { .. })
    ));
    let mut b = vec![1.0; 9];
    assert!(matches!(m.solve(&mut b), Err(SolveError::NotFactored)));
    // Zero matrix: not positive definite, reported with its particle.
    m.add_drag(&[1.0, 1.0, 1.0]).unwrap();
    m.add_diagonal_entries(2, &[0.0, -5.0, 0.0]).unwrap();
    assert!(matches!(
        m.factor(),
        Err(SolveError::NotPositiveDefinite { particle: 2, .. })
    ));
    assert!(matches!(m.solve(&mut b), Err(SolveError::NotFactored)));
    m.clear();
    m.add_drag(&[1.0, 1.0, f64::NAN]).unwrap();
    assert!(matches!(
        m.factor(),
        Err(SolveError::NonFinite { particle: 2 })
    ));
}

/// Relative velocity `dh/dt` of a pair pushed together by ±F along n, from the assembled
/// sparse system (drag + lubrication), 3D full level.
fn approach_rate(ai: f64, aj: f64, h: f64, force: f64, m: &mut SparseResistance) -> f64 {
    let n = Vector3::new(0.0, 0.6, 0.8);
    let xi = 2.0 * h / (ai + aj);
    m.clear();
    m.add_drag(&[ai, aj]).unwrap();
    m.add_pair(
        0,
        1,
        &pair_resistance(ai, aj, n, xi, LubricationLevel::Full),
    )
    .unwrap();
    m.factor().unwrap();
    let mut b = vec![0.0; 12];
    for k in 0..3 {
        b[k] = force * n[k];
        b[6 + k] = -force * n[k];
    }
    m.solve(&mut b).unwrap();
    let ui = Vector3::new(b[0], b[1], b[2]);
    let uj = Vector3::new(b[6], b[7], b[8]);
    (uj - ui).dot(&n)
}

#[test]
fn a_pair_pushed_together_slows_as_one_over_h_predicts() {
    // dh/dt = −(a_i+a_j) F s / (a_i a_j s + K (a_i+a_j)), s = ξ+δ, K = a_i g1(λ): integrating
    // ds/dt = 2/(a_i+a_j) dh/dt gives a_i a_j (s − s0) + K (a_i+a_j) ln(s/s0) = −2 F t.
    // At small gaps the drag term fades and the gap decays exponentially, the 1/h squeeze.
    for &(ai, aj) in &[(1.0, 1.0), (1.0, 1.4), (1.4, 1.0)] {
        let force = 2.0;
        let sum = ai + aj;
        let k = ai * suspension::lubrication::g::xa(aj / ai);
        let delta = DEFAULT_DELTA;
        let mut m = SparseResistance::new(2, 6).unwrap();
        let h0 = 0.4;
        let s_of = |h: f64| 2.0 * h / sum + delta;
        let s0 = s_of(h0);
        let t_of = |s: f64| -(ai * aj * (s - s0) + k * sum * (s / s0).ln()) / (2.0 * force);
        // Integrate until the analytic solution reaches ξ = 2δ (the model clamps ξ ≥ 0).
        let t_end = t_of(3.0 * delta);
        let steps = 2000;
        let dt = t_end / steps as f64;
        let mut h = h0;
        let mut t = 0.0;
        let mut checked = 0;
        for step in 0..steps {
            // RK4 in h.
            let f = |h: f64, m: &mut SparseResistance| approach_rate(ai, aj, h, force, m);
            let k1 = f(h, &mut m);
            let k2 = f(h + 0.5 * dt * k1, &mut m);
            let k3 = f(h + 0.5 * dt * k2, &mut m);
            let k4 = f(h + dt * k3, &mut m);
            h += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            t += dt;
            if step % 200 == 199 {
                let t_exact = t_of(s_of(h));
                assert!(
                    (t - t_exact).abs() < 1e-6 * t,
                    "ai {ai} aj {aj}: t {t} vs analytic {t_exact} at h {h}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 10);
        assert!(
            h > 0.0 && h < 1e-2 * h0,
            "gap {h} should have closed to below 1% of h0"
        );
        // Late times: d ln s/dt → −2F/(K (a_i+a_j)), the pure lubrication rate.
        let s = s_of(h);
        let rate = approach_rate(ai, aj, h, force, &mut m) * 2.0 / sum / s;
        let lub = -2.0 * force / (k * sum);
        assert!(
            (rate - lub).abs() < 0.02 * lub.abs(),
            "rate {rate} vs {lub}"
        );
    }
}

#[test]
fn regularisation_delta_moves_the_singularity() {
    let p = pair_resistance_delta(1.0, 1.0, Vector3::x(), 0.0, 1e-2, LubricationLevel::Full);
    assert!(close(p.xa[0], 0.25 / 1e-2, 1e-14));
    assert!(close(p.ya[0], (1e2f64).ln() / 6.0, 1e-14));
}
