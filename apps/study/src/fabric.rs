//! The fabric of the frictional network: how contact directions are distributed in the
//! flow–gradient plane. The paper's first claim is that frictional contacts form chains along
//! the compression axis at low stress and isotropic loops at high stress; the fabric tensor
//! `R = ⟨n nᵀ⟩` over frictional contacts measures it (`n` the unit vector between the centres).

use graph_persistence::PeriodicBox;
use serde::{Deserialize, Serialize};
use suspension::frame::{Frame, InteractionKind};

/// The in-plane (flow x, gradient y) fabric of one frame's frictional contacts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Fabric {
    /// Frictional contacts measured.
    pub contacts: usize,
    /// `√((Rxx − Ryy)² + 4 Rxy²) / (Rxx + Ryy)`: 0 for directions spread evenly in the plane,
    /// 1 for contacts all along one direction.
    pub anisotropy: f64,
    /// Direction of the principal axis, degrees in `[0, 180)` from the flow direction. Under
    /// the simulator's shear (`u_x = γ̇ y`) the compression axis is at 135°.
    pub angle_deg: f64,
}

/// The fabric of `frame`'s frictional contacts (`None` when it has none, or its box is
/// invalid).
pub fn frame_fabric(frame: &Frame) -> Option<Fabric> {
    let [lx, ly, lz] = frame.box_lengths;
    let bx = if frame.dim == 2 {
        PeriodicBox::new_2d(lx, ly)
    } else {
        PeriodicBox::new_3d(lx, ly, lz)
    }
    .ok()?
    .with_shear_offset(frame.shear_offset)
    .ok()?;
    let (mut xx, mut yy, mut xy, mut count) = (0.0, 0.0, 0.0, 0usize);
    for c in &frame.interactions {
        if c.kind != InteractionKind::Frictional {
            continue;
        }
        let (pi, pj) = (frame.positions.get(c.i)?, frame.positions.get(c.j)?);
        let t = bx.translation(c.shift);
        let d: Vec<f64> = (0..3).map(|k| pj[k] + t[k] - pi[k]).collect();
        let norm = d.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm.is_nan() || norm <= 0.0 {
            continue;
        }
        let (nx, ny) = (d[0] / norm, d[1] / norm);
        xx += nx * nx;
        yy += ny * ny;
        xy += nx * ny;
        count += 1;
    }
    if count == 0 || xx + yy <= 0.0 {
        return None;
    }
    let anisotropy = ((xx - yy).powi(2) + 4.0 * xy * xy).sqrt() / (xx + yy);
    let angle = 0.5 * (2.0 * xy).atan2(xx - yy).to_degrees();
    Some(Fabric {
        contacts: count,
        anisotropy,
        angle_deg: angle.rem_euclid(180.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use suspension::frame::Interaction;

    fn contact(i: usize, j: usize, kind: InteractionKind, shift: [i32; 3]) -> Interaction {
        Interaction {
            i,
            j,
            kind,
            sliding: false,
            fn_total: 1.0,
            fn_spring: 1.0,
            ft: 0.0,
            shift,
        }
    }

    fn frame(positions: Vec<[f64; 3]>, interactions: Vec<Interaction>) -> Frame {
        Frame {
            dim: 2,
            strain: 0.0,
            shear_offset: 0.0,
            box_lengths: [10.0, 10.0, 0.0],
            shear_rate: 1.0,
            stress: 1.0,
            radii: vec![1.0; positions.len()],
            positions,
            interactions,
        }
    }

    #[test]
    fn one_chain_along_the_compression_axis() {
        // j sits at (−1, +1)/√2·2 from i: the direction 135° from the flow axis.
        let s = std::f64::consts::SQRT_2;
        let f = frame(
            vec![[5.0, 5.0, 0.0], [5.0 - s, 5.0 + s, 0.0]],
            vec![contact(0, 1, InteractionKind::Frictional, [0; 3])],
        );
        let fab = frame_fabric(&f).unwrap();
        assert_eq!(fab.contacts, 1);
        assert!((fab.anisotropy - 1.0).abs() < 1e-12, "{fab:?}");
        assert!((fab.angle_deg - 135.0).abs() < 1e-9, "{fab:?}");
    }

    #[test]
    fn crossing_the_boundary_and_isotropic_pairs() {
        // 0–1 along x through the periodic wall (j's image one box to the right), 0–2 along y;
        // the frictionless contact along the diagonal is not in the fabric.
        let f = frame(
            vec![
                [9.0, 5.0, 0.0],
                [1.0, 5.0, 0.0],
                [9.0, 7.0, 0.0],
                [8.0, 4.0, 0.0],
            ],
            vec![
                contact(0, 1, InteractionKind::Frictional, [1, 0, 0]),
                contact(0, 2, InteractionKind::Frictional, [0; 3]),
                contact(0, 3, InteractionKind::Frictionless, [0; 3]),
            ],
        );
        let fab = frame_fabric(&f).unwrap();
        assert_eq!(fab.contacts, 2);
        assert!(fab.anisotropy < 1e-12, "{fab:?}");
        // Without the shift the pair 0–1 would point along −x: still the x axis, same fabric;
        // a frame without frictional contacts has none.
        let none = frame(
            vec![[0.0; 3], [1.0, 0.0, 0.0]],
            vec![contact(0, 1, InteractionKind::Frictionless, [0; 3])],
        );
        assert_eq!(frame_fabric(&none), None);
    }
}
