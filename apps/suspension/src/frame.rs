//! One snapshot of the interaction network: what the study reads, whichever simulator wrote it
//! (ours, or LF_DEM through `lfdem`).

use serde::{Deserialize, Serialize};

/// What a pair interaction is at the moment of the frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InteractionKind {
    /// Gap open, within the lubrication range.
    Lubrication,
    /// In contact, spring normal force below the critical load: no friction.
    Frictionless,
    /// In contact above the critical load: Coulomb friction active (sticking or sliding).
    Frictional,
}

impl InteractionKind {
    /// The name written in frame files: `lubrication`, `frictionless` or `frictional`.
    pub fn as_str(&self) -> &'static str {
        match self {
            InteractionKind::Lubrication => "lubrication",
            InteractionKind::Frictionless => "frictionless",
            InteractionKind::Frictional => "frictional",
        }
    }
}

/// One interacting pair `(i, j)` of a frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interaction {
    /// First particle (index into the frame's particle arrays).
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// Lubrication, frictionless contact or frictional contact.
    pub kind: InteractionKind,
    /// Frictional contacts only: the spring sits on the Coulomb cone (sliding).
    pub sliding: bool,
    /// Normal contact force, spring + dashpot, in F0 units, positive when repulsive
    /// (LF_DEM's "norm of the normal part of the contact force"). 0 for lubrication.
    pub fn_total: f64,
    /// Spring part of the normal contact force (the one the critical load compares with).
    pub fn_spring: f64,
    /// Magnitude of the tangential contact force.
    pub ft: f64,
    /// Integer lattice shift of the image of `j` seen from `i` (the convention of apps/DESIGN.md;
    /// `shift[2] = 0` in 2D).
    pub shift: [i32; 3],
}

/// A snapshot of particles and their interactions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// 2 or 3.
    pub dim: usize,
    /// Accumulated strain γ.
    pub strain: f64,
    /// Lees–Edwards offset Δx ∈ [0, L_x).
    pub shear_offset: f64,
    /// Box side lengths `[L_x, L_y, L_z]` (`L_z = 0` in 2D).
    pub box_lengths: [f64; 3],
    /// Shear rate γ̇/γ̇0 at the frame.
    pub shear_rate: f64,
    /// The stress that normalises network forces, `F = f_n / stress`: the imposed σ̃ under
    /// stress control, the measured shear stress under rate control.
    pub stress: f64,
    /// Particle radii (1 or 1.4).
    pub radii: Vec<f64>,
    /// Positions in the primary cell `[0, L)` (z = 0 in 2D).
    pub positions: Vec<[f64; 3]>,
    /// Interacting pairs.
    pub interactions: Vec<Interaction>,
}
