//! A periodic simulation box with an optional Lees–Edwards offset, for users who hold
//! coordinates and need minimum-image edges with lattice shifts.
//!
//! Convention (one for the whole project): positions live in `[0, L_x) × [0, L_y) (× [0, L_z))`;
//! the Lees–Edwards offset is `Δx = (γ L_y) mod L_x ∈ [0, L_x)`; the image of `j` under the
//! integer shift `s` sits at `x_j + s_x L_x + s_y Δx`, `y_j + s_y L_y`, `z_j + s_z L_z`, so
//! `r_ij = x_j − x_i + s_x L_x x̂ + s_y (L_y ŷ + Δx x̂) + s_z L_z ẑ`. The minimum image is the `s`
//! with the smallest `|r_ij|`. Reversing a pair negates its shift.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why a box could not be built.
#[derive(Debug, Error, PartialEq)]
pub enum BoxError {
    /// A side length was not a positive finite number.
    #[error("box length along {axis} must be positive and finite, got {value}")]
    BadLength {
        /// "x", "y" or "z".
        axis: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The shear offset or strain was not finite.
    #[error("Lees-Edwards shear offset must be finite, got {0}")]
    BadOffset(f64),
}

/// 2⁵²: every float at least this large in magnitude is an integer.
const INTEGRAL_FROM: f64 = 4_503_599_627_370_496.0;

/// `x.round()` (half away from zero), bit for bit, without the libm call `f64::round`
/// compiles to on baseline x86-64 (no SSE4.1 rounding instruction). `minimum_image` runs for
/// every candidate pair; in the simulator's initial relaxation that call was most of the 5 %
/// `round` took in a profile (2D N = 500: start-up 1.25 → 1.0 s; steps unchanged).
#[inline]
fn round(x: f64) -> f64 {
    if x.is_nan() || x.abs() >= INTEGRAL_FROM {
        return x; // integral already, infinite or NaN
    }
    let t = (x as i64) as f64; // truncated toward zero, exactly
    let r = if (x - t).abs() >= 0.5 {
        t + x.signum()
    } else {
        t
    };
    r.copysign(x)
}

/// `x.floor()`, bit for bit, without the libm call (as [`round`]).
#[inline]
fn floor(x: f64) -> f64 {
    if x.is_nan() || x.abs() >= INTEGRAL_FROM {
        return x;
    }
    let t = (x as i64) as f64;
    let r = if x < t { t - 1.0 } else { t };
    r.copysign(x)
}

/// A 2D or 3D periodic box, possibly sheared (Lees–Edwards: images across the y boundary are
/// displaced along x by `shear_offset`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeriodicBox {
    lengths: [f64; 3],
    dim: usize,
    shear_offset: f64,
}

fn check_length(axis: &'static str, value: f64) -> Result<f64, BoxError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(BoxError::BadLength { axis, value })
    }
}

impl PeriodicBox {
    /// A 2D box `L_x × L_y` with no shear.
    pub fn new_2d(lx: f64, ly: f64) -> Result<Self, BoxError> {
        Ok(PeriodicBox {
            lengths: [check_length("x", lx)?, check_length("y", ly)?, 0.0],
            dim: 2,
            shear_offset: 0.0,
        })
    }

    /// A 3D box `L_x × L_y × L_z` with no shear.
    pub fn new_3d(lx: f64, ly: f64, lz: f64) -> Result<Self, BoxError> {
        Ok(PeriodicBox {
            lengths: [
                check_length("x", lx)?,
                check_length("y", ly)?,
                check_length("z", lz)?,
            ],
            dim: 3,
            shear_offset: 0.0,
        })
    }

    /// The same box with Lees–Edwards offset `dx`, reduced into `[0, L_x)`.
    pub fn with_shear_offset(mut self, dx: f64) -> Result<Self, BoxError> {
        if !dx.is_finite() {
            return Err(BoxError::BadOffset(dx));
        }
        self.shear_offset = dx.rem_euclid(self.lengths[0]);
        if self.shear_offset >= self.lengths[0] {
            self.shear_offset = 0.0;
        }
        Ok(self)
    }

    /// The same box at accumulated strain `γ`: offset `(γ L_y) mod L_x`.
    pub fn with_strain(self, strain: f64) -> Result<Self, BoxError> {
        let ly = self.lengths[1];
        self.with_shear_offset(strain * ly)
    }

    /// Spatial dimension, 2 or 3.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Side lengths `[L_x, L_y, L_z]` (`L_z = 0` in 2D).
    pub fn lengths(&self) -> [f64; 3] {
        self.lengths
    }

    /// The Lees–Edwards offset `Δx ∈ [0, L_x)`.
    pub fn shear_offset(&self) -> f64 {
        self.shear_offset
    }

    /// Area (2D) or volume (3D).
    pub fn volume(&self) -> f64 {
        self.lengths[..self.dim].iter().product()
    }

    /// The translation of the image under integer shift `s`.
    pub fn translation(&self, s: [i32; 3]) -> [f64; 3] {
        let [lx, ly, lz] = self.lengths;
        let z = if self.dim == 3 { s[2] as f64 * lz } else { 0.0 };
        [
            s[0] as f64 * lx + s[1] as f64 * self.shear_offset,
            s[1] as f64 * ly,
            z,
        ]
    }

    /// Wraps a position into the primary cell; returns the wrapped position and the shift `s`
    /// such that `wrapped + translation(s) = x`.
    pub fn wrap(&self, x: [f64; 3]) -> ([f64; 3], [i32; 3]) {
        let [lx, ly, lz] = self.lengths;
        let mut p = x;
        let sy = floor(p[1] / ly);
        p[1] -= sy * ly;
        p[0] -= sy * self.shear_offset;
        let sx = floor(p[0] / lx);
        p[0] -= sx * lx;
        let mut sz = 0.0;
        if self.dim == 3 {
            sz = floor(p[2] / lz);
            p[2] -= sz * lz;
        }
        // Round-off can land exactly on the upper face; keep the half-open interval.
        for (k, &l) in self.lengths[..self.dim].iter().enumerate() {
            if p[k] >= l {
                p[k] -= l;
            }
            if p[k] < 0.0 {
                p[k] = 0.0;
            }
        }
        (p, [sx as i32, sy as i32, sz as i32])
    }

    /// Minimum-image separation `r_ij` from `x_i` to the nearest image of `x_j`, and that
    /// image's shift. Exact for any offset: every `s_y` that could beat the best candidate is
    /// tried. The search visits at most `L_x/(2 L_y) + 2` rows of images each way, whatever
    /// the input: positions so far out that the reductions lose all precision (or NaN) give a
    /// meaningless image, not an endless search.
    pub fn minimum_image(&self, xi: [f64; 3], xj: [f64; 3]) -> ([f64; 3], [i32; 3]) {
        let [lx, ly, lz] = self.lengths;
        let d = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
        let (dz, sz) = if self.dim == 3 {
            let s = -round(d[2] / lz);
            (d[2] + s * lz, s as i32)
        } else {
            (0.0, 0)
        };
        let best_x = |sy: f64| {
            let x = d[0] + sy * self.shear_offset;
            let sx = -round(x / lx);
            (x + sx * lx, sx)
        };
        let sy0 = -round(d[1] / ly);
        let (x0, sx0) = best_x(sy0);
        let y0 = d[1] + sy0 * ly;
        let mut best = ([x0, y0, dz], [sx0 as i32, sy0 as i32, sz]);
        let mut best_r2 = x0 * x0 + y0 * y0;
        // Other rows of images can only win while their y distance alone is smaller. With the
        // row of `sy0` reduced, |x0| <= L_x/2 and |y0| <= L_y/2, so no row beyond
        // L_x/(2 L_y) + 2 can: the bound ends the search where round-off (positions 2^52
        // boxes away, NaN) keeps `y` from growing. Only checked past the second row.
        for dir in [-1.0, 1.0] {
            let mut k = 1.0;
            loop {
                let sy = sy0 + dir * k;
                let y = d[1] + sy * ly;
                if y * y >= best_r2 || (k > 2.0 && k > 0.5 * lx / ly + 2.0) {
                    break;
                }
                let (x, sx) = best_x(sy);
                let r2 = x * x + y * y;
                if r2 < best_r2 {
                    best_r2 = r2;
                    best = ([x, y, dz], [sx as i32, sy as i32, sz]);
                }
                k += 1.0;
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::{floor, round};
    use proptest::prelude::*;

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn rounding_equals_the_standard_library_at_the_edges() {
        let edges = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            -2.5,
            0.49999999999999994,
            -0.49999999999999994,
            1e-300,
            -1e-300,
            4503599627370495.5,
            -4503599627370495.5,
            4503599627370496.0,
            9007199254740993.0,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
        ];
        for x in edges {
            assert!(same(round(x), x.round()), "round({x:e}) = {:e}", round(x));
            assert!(same(floor(x), x.floor()), "floor({x:e}) = {:e}", floor(x));
        }
    }

    proptest! {
        #[test]
        fn rounding_equals_the_standard_library(bits in any::<u64>(), small in -1e6f64..1e6) {
            for x in [f64::from_bits(bits), small, small.fract()] {
                prop_assert!(same(round(x), x.round()), "round({x:e})");
                prop_assert!(same(floor(x), x.floor()), "floor({x:e})");
            }
        }
    }
}
