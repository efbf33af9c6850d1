//! The canned jobs: `study quick` (the README's first command: a small 2D sweep, a small size
//! comparison and the report within about ten minutes on 2 cores) and `study full` (the
//! paper's sizes; days of CPU; resumable).

use crate::sweep::{grid, SweepSettings};
use serde::Serialize;

/// One sweep of a preset.
#[derive(Clone, Debug, Serialize)]
pub struct PresetSweep {
    /// Sub-folder name.
    pub name: &'static str,
    /// Settings.
    pub settings: SweepSettings,
    /// (dim, φ, σ̃, N) states.
    pub states: Vec<(usize, f64, f64, usize)>,
}

/// `study quick`: 2D, φ_A = 0.78, N = 300 and N = 150 (two sizes, so that the boundary
/// comparison of figure 9 exists), σ̃ ∈ {0.5, 1, 2, 5, 10}, 4 strain units (the first dropped
/// as transient), frames every 0.02. Fidelity `drag`: `full` costs 5–10× more per strain
/// (apps/suspension/docs/performance.md), beyond the budget. σ̃ = 50 is
/// left out: at φ_A = 0.78 its η_r ≈ 10³ makes the stiff, slow run alone exceed the budget
/// (measured: under 2 strain units in 10 minutes at N = 300).
pub fn quick() -> Vec<PresetSweep> {
    let settings = SweepSettings {
        strain: 4.0,
        frame_every: 0.02,
        fidelity: suspension::Fidelity::Drag,
        transient: 1.0,
        triangles: false,
        seed: 1,
        disp_max: None,
        tolerance: None,
        force_scale: Default::default(),
        integrator: Default::default(),
    };
    let states = grid(&[2], &[0.78], &QUICK_STRESSES, &[300, 150]);
    vec![PresetSweep {
        name: "sweep",
        settings,
        states,
    }]
}

/// The stresses of `study quick`.
pub const QUICK_STRESSES: [f64; 5] = [0.5, 1.0, 2.0, 5.0, 10.0];

/// The paper's stresses.
pub const PAPER_STRESSES: [f64; 8] = [0.1, 0.5, 1.0, 2.0, 5.0, 10.0, 50.0, 100.0];

/// The paper's 2D stresses on this simulator's area scale: 2.8 × [`PAPER_STRESSES`]
/// (the monolayer depth of apps/study/docs/force-scale), written out so that folder names and
/// labels are exact.
pub const PAPER_STRESSES_2D: [f64; 8] = [0.28, 1.4, 2.8, 5.6, 14.0, 28.0, 140.0, 280.0];

/// `study full`: the paper's campaign at the `full` fidelity: 3D N = 500 at φ ∈ {0.50, 0.54,
/// 0.56, 0.57} and 2D N = 2000 at φ_A ∈ {0.72, 0.76, 0.78, 0.79} (the paper's fractions), every
/// paper stress, 10 strain units (the paper ran 20) with frames every 0.01; then the size
/// study at σ̃ ∈ {1, 10, 100}: 3D φ = 0.56 at N = 1000 and 2000, 2D φ_A = 0.78 at N = 500,
/// 1000 and 4000 (the report joins them with the main sweeps' points at the same state).
/// 3D runs first, its size study included: its points are the cheaper ones, so a campaign
/// that runs for a few hours has the whole 3D answer (flow curves, scaling law, boundary
/// study) before the first 2D point. The paper's 2D stresses and forces carry
/// the reference simulator's older monolayer depth (apps/study/docs/force-scale: the only
/// convention that reproduces its 2D force thresholds), so its 2D state σ̃ is this
/// simulator's 2.8 σ̃: the 2D sweeps run at [`PAPER_STRESSES_2D`] and scale their forces by
/// `monolayer-depth`. 3D needs neither.
pub fn full() -> Vec<PresetSweep> {
    let settings = SweepSettings {
        strain: CAMPAIGN_STRAIN,
        frame_every: 0.01,
        fidelity: suspension::Fidelity::Full,
        transient: 1.0,
        triangles: false,
        seed: 1,
        disp_max: Some(CAMPAIGN_DISP_MAX),
        tolerance: None,
        force_scale: Default::default(),
        integrator: CAMPAIGN_INTEGRATOR,
    };
    let settings_2d = SweepSettings {
        force_scale: crate::convert::ForceScale::MonolayerDepth,
        ..settings.clone()
    };
    vec![
        PresetSweep {
            name: "sweep-3d",
            settings: settings.clone(),
            states: grid(&[3], &[0.50, 0.54, 0.56, 0.57], &PAPER_STRESSES, &[500]),
        },
        PresetSweep {
            name: "size-3d",
            settings: settings.clone(),
            states: grid(&[3], &[0.56], &SIZE_STRESSES, &[1000, 2000]),
        },
        PresetSweep {
            name: "sweep-2d",
            settings: settings_2d.clone(),
            states: grid(&[2], &[0.72, 0.76, 0.78, 0.79], &PAPER_STRESSES_2D, &[2000]),
        },
        PresetSweep {
            name: "size-2d",
            settings: settings_2d,
            states: grid(&[2], &[0.78], &SIZE_STRESSES_2D, &[500, 1000, 4000]),
        },
    ]
}

/// The sweeps of `sweeps` named in `names`, in that order (all of them, in theirs, when
/// `names` is empty); an unknown or repeated name is refused with the names there are.
pub fn select(sweeps: Vec<PresetSweep>, names: &[String]) -> Result<Vec<PresetSweep>, String> {
    if names.is_empty() {
        return Ok(sweeps);
    }
    let known: Vec<&str> = sweeps.iter().map(|s| s.name).collect();
    let mut chosen = Vec::with_capacity(names.len());
    for (k, name) in names.iter().enumerate() {
        if names[..k].contains(name) {
            return Err(format!("sweep `{name}` is named twice"));
        }
        match sweeps.iter().find(|s| s.name == name) {
            Some(s) => chosen.push(s.clone()),
            None => {
                return Err(format!(
                    "no sweep `{name}` in this preset (it has {})",
                    known.join(", ")
                ))
            }
        }
    }
    Ok(chosen)
}

/// The campaign's integrator: second order, whose error at a given step is far below the
/// Euler scheme's in the thickened state, where Euler's grows with the stress
/// (apps/suspension/docs/tolerance).
pub const CAMPAIGN_INTEGRATOR: suspension::Integrator = suspension::Integrator::Midpoint;

/// The campaign's step bound with [`CAMPAIGN_INTEGRATOR`]: by paired windows against the
/// converged explicit scheme (apps/suspension/docs/scheme-pairs), 2D σ̃ = 10: +0.01 % ± 0.11 %;
/// 3D σ̃ = 1: −0.02 % ± 0.01 %; 3D σ̃ = 10: −0.03 % ± 0.07 % (four windows), where 10⁻²
/// missed two windows by −3.8 % and +2.3 %.
pub const CAMPAIGN_DISP_MAX: f64 = 3e-3;

/// Strain of every campaign run.
pub const CAMPAIGN_STRAIN: f64 = 10.0;

/// The stresses of the campaign's size study.
pub const SIZE_STRESSES: [f64; 3] = [1.0, 10.0, 100.0];

/// The size study's 2D stresses: 2.8 × [`SIZE_STRESSES`], as [`PAPER_STRESSES_2D`].
pub const SIZE_STRESSES_2D: [f64; 3] = [2.8, 28.0, 280.0];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convert::{ForceScale, MONOLAYER_DEPTH};

    #[test]
    fn a_selection_keeps_the_order_asked_and_refuses_unknown_or_repeated_names() {
        let names = |v: Vec<PresetSweep>| v.iter().map(|s| s.name).collect::<Vec<_>>();
        assert_eq!(
            names(select(full(), &[]).unwrap()),
            ["sweep-3d", "size-3d", "sweep-2d", "size-2d"]
        );
        let asked = ["size-2d".to_string(), "sweep-3d".to_string()];
        assert_eq!(
            names(select(full(), &asked).unwrap()),
            ["size-2d", "sweep-3d"]
        );
        let e = select(full(), &["sweep-4d".to_string()]).unwrap_err();
        assert!(
            e.contains("sweep-4d") && e.contains("sweep-3d, size-3d"),
            "{e}"
        );
        let twice = ["size-3d".to_string(), "size-3d".to_string()];
        assert!(select(full(), &twice).unwrap_err().contains("twice"));
    }

    #[test]
    fn the_2d_stresses_are_the_papers_times_the_monolayer_depth() {
        for (a, b) in PAPER_STRESSES_2D
            .iter()
            .zip(PAPER_STRESSES)
            .chain(SIZE_STRESSES_2D.iter().zip(SIZE_STRESSES))
        {
            assert!((a / b - MONOLAYER_DEPTH).abs() < 1e-12, "{a} vs {b}");
        }
        for p in full() {
            let dim = p.states[0].0;
            assert!(p.states.iter().all(|s| s.0 == dim));
            let want = if dim == 2 {
                ForceScale::MonolayerDepth
            } else {
                ForceScale::Area
            };
            assert_eq!(p.settings.force_scale, want, "{}", p.name);
        }
    }
}
