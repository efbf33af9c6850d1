//! `PeriodicBox` against brute force over neighbouring images.
#![allow(clippy::needless_range_loop)]

use graph_persistence::PeriodicBox;
use proptest::prelude::*;

/// The nearest image by trying every shift in a generous range.
fn brute_force(b: &PeriodicBox, xi: [f64; 3], xj: [f64; 3]) -> (f64, [i32; 3]) {
    let range = if b.dim() == 3 { -3..=3 } else { 0..=0 };
    let mut best = (f64::INFINITY, [0; 3]);
    for sx in -4..=4 {
        for sy in -3..=3 {
            for sz in range.clone() {
                let t = b.translation([sx, sy, sz]);
                let r: f64 = (0..3).map(|k| (xj[k] + t[k] - xi[k]).powi(2)).sum();
                if r < best.0 - 1e-12 {
                    best = (r, [sx, sy, sz]);
                }
            }
        }
    }
    best
}

fn point(b: &PeriodicBox, f: [f64; 3]) -> [f64; 3] {
    let l = b.lengths();
    [f[0] * l[0], f[1] * l[1], f[2] * l[2]]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, .. ProptestConfig::default() })]

    #[test]
    fn minimum_image_is_the_nearest_image(
        three in any::<bool>(),
        lx in 5.0f64..20.0, ly in 5.0f64..20.0, lz in 5.0f64..20.0,
        strain in prop_oneof![Just(0.0), -3.0f64..3.0, Just(0.5), Just(1.7)],
        fi in prop::array::uniform3(0.0f64..1.0), fj in prop::array::uniform3(0.0f64..1.0),
    ) {
        let b = if three { PeriodicBox::new_3d(lx, ly, lz) } else { PeriodicBox::new_2d(lx, ly) }
            .unwrap()
            .with_strain(strain)
            .unwrap();
        prop_assert!(b.shear_offset() >= 0.0 && b.shear_offset() < lx);
        let (xi, xj) = if three { (point(&b, fi), point(&b, fj)) } else {
            (point(&b, [fi[0], fi[1], 0.0]), point(&b, [fj[0], fj[1], 0.0]))
        };
        let (sep, shift) = b.minimum_image(xi, xj);
        let (r2, _) = brute_force(&b, xi, xj);
        let got: f64 = sep.iter().map(|c| c * c).sum();
        prop_assert!((got - r2).abs() < 1e-9 * (1.0 + r2), "|r|² {} vs brute force {}", got, r2);
        // The separation is the one the shift's image gives.
        let t = b.translation(shift);
        for k in 0..3 {
            prop_assert!((xj[k] + t[k] - xi[k] - sep[k]).abs() < 1e-9);
        }
        // Reversing the pair negates the shift (away from exact ties).
        let (sep_back, shift_back) = b.minimum_image(xj, xi);
        let back: f64 = sep_back.iter().map(|c| c * c).sum();
        prop_assert!((back - got).abs() < 1e-9 * (1.0 + got));
        if (back - got).abs() < 1e-12 && brute_force_unique(&b, xi, xj) {
            prop_assert_eq!(shift_back, [-shift[0], -shift[1], -shift[2]]);
        }
    }

    #[test]
    fn wrap_lands_in_the_cell_and_undoes(
        x in prop::array::uniform3(-60.0f64..60.0), offset in -25.0f64..25.0,
    ) {
        let b = PeriodicBox::new_3d(7.0, 9.0, 11.0).unwrap().with_shear_offset(offset).unwrap();
        let (w, s) = b.wrap(x);
        for k in 0..3 {
            prop_assert!(w[k] >= 0.0 && w[k] < b.lengths()[k], "component {} = {}", k, w[k]);
        }
        let t = b.translation(s);
        for k in 0..3 {
            prop_assert!((w[k] + t[k] - x[k]).abs() < 1e-9);
        }
    }
}

/// True when the nearest image is unique (no tie within round-off).
fn brute_force_unique(b: &PeriodicBox, xi: [f64; 3], xj: [f64; 3]) -> bool {
    let (best, _) = brute_force(b, xi, xj);
    let mut count = 0;
    let range = if b.dim() == 3 { -3..=3 } else { 0..=0 };
    for sx in -4..=4 {
        for sy in -3..=3 {
            for sz in range.clone() {
                let t = b.translation([sx, sy, sz]);
                let r: f64 = (0..3).map(|k| (xj[k] + t[k] - xi[k]).powi(2)).sum();
                if (r - best).abs() < 1e-9 {
                    count += 1;
                }
            }
        }
    }
    count == 1
}

#[test]
fn hand_worked_lees_edwards_image() {
    // 10 × 10 box, offset 3: the image of j across the top sits 3 to the right.
    let b = PeriodicBox::new_2d(10.0, 10.0)
        .unwrap()
        .with_shear_offset(3.0)
        .unwrap();
    let (sep, shift) = b.minimum_image([1.0, 9.5, 0.0], [3.5, 0.5, 0.0]);
    // j's image at s = (0, 1) is at x = 6.5 (r_x = 5.5); at s = (−1, 1), x = −3.5 (r_x = −4.5).
    assert_eq!(shift, [-1, 1, 0]);
    assert!((sep[0] + 4.5).abs() < 1e-12 && (sep[1] - 1.0).abs() < 1e-12);
    assert_eq!(b.volume(), 100.0);
    // Offsets beyond one box length reduce modulo L_x.
    let c = PeriodicBox::new_2d(10.0, 10.0)
        .unwrap()
        .with_shear_offset(23.0)
        .unwrap();
    assert_eq!(c.shear_offset(), 3.0);
    let d = PeriodicBox::new_2d(10.0, 4.0)
        .unwrap()
        .with_strain(2.0)
        .unwrap();
    assert_eq!(d.shear_offset(), 8.0);
}

/// Found by fuzzing the LF_DEM reader (apps/fuzz): from a position of 2e292 the rows of
/// images stopped moving in round-off and the search never ended; NaN did the same.
#[test]
fn far_or_nan_positions_end_the_search() {
    let l = 9.661789777606845;
    let b = PeriodicBox::new_2d(l, l)
        .unwrap()
        .with_shear_offset(0.1 * l)
        .unwrap();
    let far = [0.0, 1.99584030953472e292, 0.0];
    let _ = b.minimum_image(far, [5.074943398509566, 4.657120996250931, 0.0]);
    let (sep, _) = b.minimum_image([f64::NAN, 0.0, 0.0], [1.0, 1.0, 0.0]);
    assert!(sep[0].is_nan());
    // In the cell nothing changes (the brute-force property above covers the rest).
    let (_, shift) = b.minimum_image([0.5, 0.5, 0.0], [l - 0.5, l - 0.5, 0.0]);
    assert_eq!(shift, [-1, -1, 0]);
}

#[test]
fn bad_boxes_are_errors() {
    assert!(PeriodicBox::new_2d(0.0, 1.0).is_err());
    assert!(PeriodicBox::new_3d(1.0, f64::NAN, 1.0).is_err());
    assert!(PeriodicBox::new_2d(1.0, 1.0)
        .unwrap()
        .with_shear_offset(f64::INFINITY)
        .is_err());
}
