//! Initial configurations: bidisperse radii 1 and 1.4 at equal volume (2D: area) fractions,
//! placed at random from a seed, then grown to full size while a soft harmonic repulsion
//! relaxes the overlaps away (to below 1 % of the small radius, and in practice far less).

use crate::error::SimError;
use crate::geometry::cell_list_pairs;
use crate::space::Space;
use graph_persistence::PeriodicBox;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Radius of the small particles (the length unit).
pub const SMALL: f64 = 1.0;
/// Radius of the large particles.
pub const LARGE: f64 = 1.4;
/// Largest overlap (in units of the small radius) an initial configuration may keep.
pub const MAX_INITIAL_OVERLAP: f64 = 0.01;

/// Numbers of small and large particles for N in `dim` dimensions: equal volume fractions,
/// `N_small / N_large = 1.4^dim` rounded so that the total is exactly N.
pub fn species_counts(n: usize, dim: usize) -> (usize, usize) {
    let ratio = LARGE.powi(dim as i32);
    let large = ((n as f64) / (1.0 + ratio)).round() as usize;
    let large = large.min(n);
    (n - large, large)
}

/// Radii, small first.
pub fn radii(n: usize, dim: usize) -> Vec<f64> {
    let (small, large) = species_counts(n, dim);
    let mut r = vec![SMALL; small];
    r.extend(std::iter::repeat_n(LARGE, large));
    r
}

/// An initial configuration: radii, positions in the primary cell, and the (unsheared) box.
#[derive(Clone, Debug)]
pub struct Initial {
    /// Particle radii.
    pub radii: Vec<f64>,
    /// Positions `[x, y, z]` (z = 0 in 2D).
    pub positions: Vec<[f64; 3]>,
    /// Cube (square) box at the requested φ.
    pub bx: PeriodicBox,
    /// Largest remaining overlap.
    pub max_overlap: f64,
}

/// The side of the cube holding `radii` at fraction `phi`.
pub fn box_side<S: Space>(radii: &[f64], phi: f64) -> f64 {
    let v: f64 = radii.iter().map(|&a| S::measure(a)).sum::<f64>() / phi;
    v.powf(1.0 / S::DIM as f64)
}

/// Steepest-descent step (stable for up to ~7 neighbours).
const STEP: f64 = 0.14;

/// Verlet skin of the relaxation's pair list: the list holds the pairs within contact range
/// plus this, and is rebuilt only once some particle has moved half of it.
const SKIN: f64 = 0.4;

/// Overlap relaxation by steepest descent on `E = ½ Σ δ²`; returns the final largest overlap.
fn relax(
    bx: &PeriodicBox,
    pos: &mut [[f64; 3]],
    radii: &[f64],
    scale: f64,
    target: f64,
    max_iter: usize,
) -> f64 {
    let amax = radii.iter().cloned().fold(0.0, f64::max);
    let dim = bx.dim();
    let mut worst = f64::INFINITY;
    let mut step = vec![[0.0f64; 3]; pos.len()];
    // Path length of each particle since the list was built (an upper bound on its
    // displacement, which wrapping into the box would hide).
    let mut travelled = vec![0.0f64; pos.len()];
    let mut pairs = Vec::new();
    let mut stale = true;
    for _ in 0..max_iter {
        if stale {
            pairs = cell_list_pairs(bx, pos, 2.0 * amax * scale + SKIN);
            travelled.iter_mut().for_each(|t| *t = 0.0);
            stale = false;
        }
        worst = 0.0;
        for s in step.iter_mut() {
            *s = [0.0; 3];
        }
        for &(i, j) in &pairs {
            let (i, j) = (i as usize, j as usize);
            let (r, _) = bx.minimum_image(pos[i], pos[j]);
            let d = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
            let overlap = (radii[i] + radii[j]) * scale - d;
            if overlap <= 0.0 {
                continue;
            }
            worst = f64::max(worst, overlap);
            let inv = if d > 1e-12 { 1.0 / d } else { 0.0 };
            for k in 0..dim {
                let push = overlap * r[k] * inv;
                step[i][k] -= push;
                step[j][k] += push;
            }
        }
        if worst <= target {
            break;
        }
        for ((p, s), t) in pos.iter_mut().zip(&step).zip(travelled.iter_mut()) {
            let moved = [
                p[0] + STEP * s[0],
                p[1] + STEP * s[1],
                if dim == 3 { p[2] + STEP * s[2] } else { 0.0 },
            ];
            *t += STEP * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
            stale |= *t > 0.5 * SKIN;
            *p = bx.wrap(moved).0;
        }
    }
    worst
}

/// Builds the initial configuration for N particles at fraction φ from `seed`.
pub fn initial<S: Space>(n: usize, phi: f64, seed: u64) -> Result<Initial, SimError> {
    let radii = radii(n, S::DIM);
    let l = box_side::<S>(&radii, phi);
    let bx = S::cube(l)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut positions: Vec<[f64; 3]> = (0..n)
        .map(|_| {
            let mut p = [0.0; 3];
            for x in p.iter_mut().take(S::DIM) {
                *x = rng.gen::<f64>() * l;
            }
            p
        })
        .collect();
    // Grow the radii from a dilute packing, relaxing at each size.
    let start = (0.3f64 / phi).min(1.0).powf(1.0 / S::DIM as f64);
    let stages = 60;
    for k in 0..=stages {
        let scale = start + (1.0 - start) * k as f64 / stages as f64;
        relax(&bx, &mut positions, &radii, scale, 1e-3, 5_000);
    }
    let mut max_overlap = relax(&bx, &mut positions, &radii, 1.0, 1e-4, 20_000);
    // Close to jamming a quench can get stuck with finite overlaps: shake and relax again
    // (deterministically, from the same generator), keeping the best configuration.
    let mut best = (max_overlap, positions.clone());
    let mut attempt = 0;
    while best.0 > 0.5 * MAX_INITIAL_OVERLAP && attempt < 40 {
        attempt += 1;
        let amp = 0.2;
        for p in positions.iter_mut() {
            let mut q = *p;
            for x in q.iter_mut().take(S::DIM) {
                *x += amp * (2.0 * rng.gen::<f64>() - 1.0);
            }
            *p = bx.wrap(q).0;
        }
        let worst = relax(&bx, &mut positions, &radii, 1.0, 1e-4, 20_000);
        if worst < best.0 {
            best = (worst, positions.clone());
        }
    }
    max_overlap = best.0;
    positions = best.1;
    if max_overlap == f64::INFINITY {
        max_overlap = 0.0;
    }
    if max_overlap > MAX_INITIAL_OVERLAP {
        return Err(SimError::Init(format!(
            "overlaps could not be relaxed below {MAX_INITIAL_OVERLAP} at phi = {phi} \
             (largest {max_overlap:.4})"
        )));
    }
    Ok(Initial {
        radii,
        positions,
        bx,
        max_overlap,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::brute_force_pairs;
    use crate::space::{Dim2, Dim3};

    #[test]
    fn species_keep_equal_volume_fractions_and_exact_n() {
        let (s, l) = species_counts(500, 3);
        assert_eq!(s + l, 500);
        assert_eq!(l, 134, "LF_DEM's N = 500 3D sample has 134 large");
        let (s, l) = species_counts(100, 2);
        assert_eq!(s + l, 100);
        let area_ratio = s as f64 / (l as f64 * 1.96);
        assert!((area_ratio - 1.0).abs() < 0.05);
    }

    fn max_overlap(init: &Initial) -> f64 {
        let pairs = brute_force_pairs(&init.bx, &init.positions, 2.8);
        pairs
            .iter()
            .map(|&(i, j)| {
                let (r, _) = init
                    .bx
                    .minimum_image(init.positions[i as usize], init.positions[j as usize]);
                let d = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
                init.radii[i as usize] + init.radii[j as usize] - d
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn dense_2d_packing_has_no_overlap_above_one_percent() {
        let init = initial::<Dim2>(100, 0.84, 3).unwrap();
        let phi: f64 = init
            .radii
            .iter()
            .map(|a| std::f64::consts::PI * a * a)
            .sum::<f64>()
            / init.bx.volume();
        assert!((phi - 0.84).abs() < 1e-12);
        assert!(max_overlap(&init) < MAX_INITIAL_OVERLAP);
    }

    #[test]
    fn dense_3d_packing_has_no_overlap_above_one_percent() {
        let init = initial::<Dim3>(80, 0.62, 4).unwrap();
        assert!(max_overlap(&init) < MAX_INITIAL_OVERLAP);
    }

    #[test]
    fn the_same_seed_gives_the_same_configuration() {
        let a = initial::<Dim2>(40, 0.7, 9).unwrap();
        let b = initial::<Dim2>(40, 0.7, 9).unwrap();
        assert_eq!(a.positions, b.positions);
        let c = initial::<Dim2>(40, 0.7, 10).unwrap();
        assert_ne!(a.positions, c.positions);
    }
}
