//! Neighbour search in the Lees–Edwards box: cell lists aware of the shear offset, and a Verlet
//! list with a skin. Separations and shifts always come from the library's
//! [`PeriodicBox::minimum_image`]; this module only decides which pairs to look at.

use graph_persistence::PeriodicBox;
use rayon::prelude::*;

/// Every pair `i < j` whose minimum-image distance is below `cutoff`, by trying all pairs.
/// The oracle of the tests; also used when the box is too small for cells.
pub fn brute_force_pairs(bx: &PeriodicBox, pos: &[[f64; 3]], cutoff: f64) -> Vec<(u32, u32)> {
    let c2 = cutoff * cutoff;
    let mut out = Vec::new();
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let (r, _) = bx.minimum_image(pos[i], pos[j]);
            if r[0] * r[0] + r[1] * r[1] + r[2] * r[2] < c2 {
                out.push((i as u32, j as u32));
            }
        }
    }
    out
}

/// Cell grid over the primary cell, cells at least `cutoff` wide.
struct Grid {
    n: [usize; 3],
    w: [f64; 3],
    /// Particle indices sorted by cell; `start[c]..start[c+1]` are the particles of cell c.
    start: Vec<usize>,
    members: Vec<u32>,
}

impl Grid {
    fn build(bx: &PeriodicBox, pos: &[[f64; 3]], cutoff: f64) -> Option<Grid> {
        let l = bx.lengths();
        let dim = bx.dim();
        let mut m = [1.0f64; 3];
        for k in 0..dim {
            m[k] = (l[k] / cutoff).floor();
            if m[k] < 3.0 {
                return None;
            }
        }
        // Cells at least `cutoff` wide, but not many more than the particles: a dilute box
        // would otherwise allocate for empty cells without bound. Wider cells find the same
        // pairs (the search spans `cutoff`, and the pairs are sorted).
        let most = 64.0 * pos.len() as f64 + 64.0;
        let total: f64 = m[..dim].iter().product();
        if total > most {
            let scale = (most / total).powf(1.0 / dim as f64);
            for x in &mut m[..dim] {
                *x = (*x * scale).floor().max(3.0);
            }
        }
        let mut n = [1usize; 3];
        let mut w = [1.0; 3];
        for k in 0..dim {
            n[k] = m[k] as usize;
            w[k] = l[k] / m[k];
        }
        let cells = n[0] * n[1] * n[2];
        let mut count = vec![0usize; cells + 1];
        let cell_of: Vec<usize> = pos.iter().map(|p| Self::cell(&n, &w, p)).collect();
        for &c in &cell_of {
            count[c + 1] += 1;
        }
        for c in 0..cells {
            count[c + 1] += count[c];
        }
        let start = count.clone();
        let mut fill = count;
        let mut members = vec![0u32; pos.len()];
        for (i, &c) in cell_of.iter().enumerate() {
            members[fill[c]] = i as u32;
            fill[c] += 1;
        }
        Some(Grid {
            n,
            w,
            start,
            members,
        })
    }

    fn index(n: &[usize; 3], x: f64, w: f64, k: usize) -> usize {
        let c = (x / w).floor();
        if c < 0.0 {
            0
        } else {
            (c as usize).min(n[k] - 1)
        }
    }

    fn cell(n: &[usize; 3], w: &[f64; 3], p: &[f64; 3]) -> usize {
        let cx = Self::index(n, p[0], w[0], 0);
        let cy = Self::index(n, p[1], w[1], 1);
        let cz = if n[2] > 1 {
            Self::index(n, p[2], w[2], 2)
        } else {
            0
        };
        (cz * n[1] + cy) * n[0] + cx
    }

    fn particles(&self, cx: usize, cy: usize, cz: usize) -> &[u32] {
        let c = (cz * self.n[1] + cy) * self.n[0] + cx;
        &self.members[self.start[c]..self.start[c + 1]]
    }
}

/// Every pair `i < j` closer than `cutoff` (minimum image), sorted, found with cell lists.
///
/// Across the y boundary the neighbouring row is displaced by the Lees–Edwards offset, so the
/// x range searched there is shifted by `∓Δx` for each particle. Falls back to
/// [`brute_force_pairs`] when the box holds fewer than three cells along an axis.
pub fn cell_list_pairs(bx: &PeriodicBox, pos: &[[f64; 3]], cutoff: f64) -> Vec<(u32, u32)> {
    let Some(grid) = Grid::build(bx, pos, cutoff) else {
        return brute_force_pairs(bx, pos, cutoff);
    };
    let dx = bx.shear_offset();
    let c2 = cutoff * cutoff;
    let nx = grid.n[0] as i64;
    let ny = grid.n[1] as i64;
    let nz = grid.n[2] as i64;
    let per_particle: Vec<Vec<u32>> = (0..pos.len())
        .into_par_iter()
        .map(|i| {
            let p = pos[i];
            let cy = Grid::index(&grid.n, p[1], grid.w[1], 1) as i64;
            let cz = if nz > 1 {
                Grid::index(&grid.n, p[2], grid.w[2], 2) as i64
            } else {
                0
            };
            let mut found = Vec::new();
            for dy in -1i64..=1 {
                let mut row = cy + dy;
                // Image row's x displacement: crossing the top adds Δx to j, so search x − Δx.
                let mut x_shift = 0.0;
                if row >= ny {
                    row -= ny;
                    x_shift = -dx;
                } else if row < 0 {
                    row += ny;
                    x_shift = dx;
                }
                let lo = ((p[0] + x_shift - cutoff) / grid.w[0]).floor() as i64;
                let hi = ((p[0] + x_shift + cutoff) / grid.w[0]).floor() as i64;
                let hi = hi.min(lo + nx - 1);
                let z_range: &[i64] = if nz > 1 { &[-1, 0, 1] } else { &[0] };
                for cx in lo..=hi {
                    let cxw = cx.rem_euclid(nx) as usize;
                    for &dz in z_range {
                        let czw = (cz + dz).rem_euclid(nz) as usize;
                        for &j in grid.particles(cxw, row as usize, czw) {
                            if (j as usize) <= i {
                                continue;
                            }
                            let (r, _) = bx.minimum_image(p, pos[j as usize]);
                            if r[0] * r[0] + r[1] * r[1] + r[2] * r[2] < c2 {
                                found.push(j);
                            }
                        }
                    }
                }
            }
            found.sort_unstable();
            found.dedup();
            found
        })
        .collect();
    let mut out = Vec::with_capacity(per_particle.iter().map(Vec::len).sum());
    for (i, js) in per_particle.into_iter().enumerate() {
        out.extend(js.into_iter().map(|j| (i as u32, j)));
    }
    out
}

/// A Verlet list: pairs within `cutoff + skin`, kept until some pair could have come within
/// `cutoff` unseen.
///
/// Safety argument: between rebuilds a pair's separation changes by its relative non-affine
/// displacement (≤ 2 max|D_i|) plus the affine part `∫|γ̇| dt · |r_y| ≤ Δγ_abs (cutoff+skin)`
/// while the pair is inside the list radius; the list is rebuilt before that sum reaches the
/// skin. The Lees–Edwards offset moves with the affine flow, so it adds nothing else.
#[derive(Clone, Debug)]
pub struct NeighborList {
    /// Interaction range the list must cover.
    pub cutoff: f64,
    /// Extra radius.
    pub skin: f64,
    /// Pairs `i < j`, sorted.
    pub pairs: Vec<(u32, u32)>,
    disp: Vec<[f64; 3]>,
    abs_strain: f64,
    valid: bool,
    /// How many times the list was built.
    pub builds: usize,
}

impl NeighborList {
    /// An empty list that will build on first use.
    pub fn new(n: usize, cutoff: f64, skin: f64) -> Self {
        NeighborList {
            cutoff,
            skin,
            pairs: Vec::new(),
            disp: vec![[0.0; 3]; n],
            abs_strain: 0.0,
            valid: false,
            builds: 0,
        }
    }

    /// Whether the list must be rebuilt before use.
    pub fn needs_rebuild(&self) -> bool {
        if !self.valid {
            return true;
        }
        let mut m = 0.0f64;
        for d in &self.disp {
            m = m.max(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        }
        2.0 * m.sqrt() + self.abs_strain * (self.cutoff + self.skin) >= self.skin
    }

    /// Rebuilds from the current positions.
    pub fn rebuild(&mut self, bx: &PeriodicBox, pos: &[[f64; 3]]) {
        self.pairs = cell_list_pairs(bx, pos, self.cutoff + self.skin);
        for d in &mut self.disp {
            *d = [0.0; 3];
        }
        self.abs_strain = 0.0;
        self.valid = true;
        self.builds += 1;
    }

    /// Rebuilds if needed.
    pub fn update(&mut self, bx: &PeriodicBox, pos: &[[f64; 3]]) {
        if self.needs_rebuild() {
            self.rebuild(bx, pos);
        }
    }

    /// Records one step: non-affine displacements `u_i dt` and the strain increment.
    pub fn record(&mut self, nonaffine: impl Iterator<Item = [f64; 3]>, dstrain: f64) {
        for (d, u) in self.disp.iter_mut().zip(nonaffine) {
            d[0] += u[0];
            d[1] += u[1];
            d[2] += u[2];
        }
        self.abs_strain += dstrain.abs();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_positions(rng: &mut ChaCha8Rng, l: [f64; 3], n: usize, dim: usize) -> Vec<[f64; 3]> {
        (0..n)
            .map(|_| {
                let mut p = [0.0; 3];
                for k in 0..dim {
                    p[k] = rng.gen::<f64>() * l[k];
                }
                p
            })
            .collect()
    }

    #[test]
    fn cell_list_matches_brute_force_in_2d_at_many_strains() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for trial in 0..60 {
            let lx = 12.0 + 9.0 * rng.gen::<f64>();
            let ly = 12.0 + 9.0 * rng.gen::<f64>();
            let strain = if trial == 0 {
                0.0
            } else {
                rng.gen::<f64>() * 7.0 - 3.0
            };
            let bx = PeriodicBox::new_2d(lx, ly)
                .unwrap()
                .with_strain(strain)
                .unwrap();
            let pos = random_positions(&mut rng, bx.lengths(), 150, 2);
            let cutoff = 2.0 + 2.0 * rng.gen::<f64>();
            let a = cell_list_pairs(&bx, &pos, cutoff);
            let b = brute_force_pairs(&bx, &pos, cutoff);
            assert_eq!(a, b, "trial {trial} strain {strain}");
        }
    }

    #[test]
    fn cell_list_matches_brute_force_in_3d_at_many_strains() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        for trial in 0..30 {
            let l = 10.0 + 4.0 * rng.gen::<f64>();
            let strain = rng.gen::<f64>() * 4.0;
            let bx = PeriodicBox::new_3d(l, l * 1.1, l * 0.95)
                .unwrap()
                .with_strain(strain)
                .unwrap();
            let pos = random_positions(&mut rng, bx.lengths(), 200, 3);
            let a = cell_list_pairs(&bx, &pos, 3.0);
            let b = brute_force_pairs(&bx, &pos, 3.0);
            assert_eq!(a, b, "trial {trial}");
        }
    }

    /// Found by fuzzing `resume` (apps/fuzz): a checkpoint's box of 1e300 overflowed the
    /// cell count; a dilute box also allocated one cell per `cutoff` of side.
    #[test]
    fn a_huge_box_keeps_its_cell_grid_to_the_particles() {
        let bx = PeriodicBox::new_2d(1e300, 1e300)
            .unwrap()
            .with_shear_offset(3e299)
            .unwrap();
        let pos = vec![[1.0, 1.0, 0.0], [2.0, 1.5, 0.0], [5e299, 5e299, 0.0]];
        assert_eq!(cell_list_pairs(&bx, &pos, 2.0), vec![(0, 1)]);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        // 80³ cells of the cutoff, capped to 50³ for 2000 particles: the same pairs.
        let bx = PeriodicBox::new_3d(40.0, 40.0, 40.0).unwrap();
        let pos = random_positions(&mut rng, bx.lengths(), 2000, 3);
        let pairs = cell_list_pairs(&bx, &pos, 0.5);
        assert!(!pairs.is_empty());
        assert_eq!(pairs, brute_force_pairs(&bx, &pos, 0.5));
    }

    #[test]
    fn particles_on_the_faces_are_found_across_the_sheared_boundary() {
        // i at the top face, j at the bottom, displaced by exactly the offset: distance 0.5.
        let bx = PeriodicBox::new_2d(12.0, 12.0)
            .unwrap()
            .with_shear_offset(4.3)
            .unwrap();
        let pos = vec![[9.0, 11.9, 0.0], [9.0 - 4.3, 0.4, 0.0], [1.0, 6.0, 0.0]];
        let pairs = cell_list_pairs(&bx, &pos, 1.0);
        assert_eq!(pairs, vec![(0, 1)]);
        let (_, s) = bx.minimum_image(pos[0], pos[1]);
        assert_eq!(s, [0, 1, 0]);
    }
}
