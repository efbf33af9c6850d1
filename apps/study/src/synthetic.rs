//! A stand-in simulator that writes *synthetic* frames (no physics): particles on a jittered
//! lattice, contacts between near neighbours with random forces that grow with the stress.
//! It exists to test the sweep, network and report machinery end to end without the real
//! simulator; nothing it produces is a measurement, and reports made from it say so.

use crate::source::{write_jsonl, FRAMES_JSONL};
use crate::sweep::{SimOutcome, Simulator, StatePoint, SweepSettings};
use anyhow::Context;
use graph_persistence::PeriodicBox;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use suspension::frame::{Frame, Interaction, InteractionKind};

/// The stand-in. `fail_first` makes the first attempt of each point stop half-way with an
/// error (leaving a partial folder), to exercise resumption; `jam_above` makes the points at
/// higher stresses end jammed half-way, to exercise how jammed points are recorded.
#[derive(Clone, Debug, Default)]
pub struct SyntheticSimulator {
    /// Fail the first attempt of every point after writing a partial marker.
    pub fail_first: bool,
    /// Points with a stress above this jam at half the strain (their frames end there).
    pub jam_above: Option<f64>,
}

impl Simulator for SyntheticSimulator {
    fn describe(&self, settings: &SweepSettings) -> String {
        format!(
            "SYNTHETIC stand-in frames (no physics; test machinery only), strain {}",
            settings.strain
        )
    }

    fn run(
        &self,
        point: &StatePoint,
        settings: &SweepSettings,
        run_dir: &Path,
        progress: &(dyn Fn(f64) + Sync),
    ) -> anyhow::Result<SimOutcome> {
        let partial = run_dir.join("partial");
        if self.fail_first && !partial.exists() {
            std::fs::write(&partial, "killed half-way")
                .with_context(|| format!("cannot write {}", partial.display()))?;
            anyhow::bail!("stand-in: simulated kill half-way");
        }
        let mut frames = synthetic_frames(point, settings);
        let jam = self
            .jam_above
            .is_some_and(|s| point.stress > s)
            .then_some(0.5 * settings.strain);
        if let Some(strain) = jam {
            frames.retain(|f| f.strain <= strain);
        }
        for f in &frames {
            progress(f.strain);
        }
        let jsonl = run_dir.join(FRAMES_JSONL);
        write_jsonl(&jsonl, &frames)
            .with_context(|| format!("cannot write {}", jsonl.display()))?;
        // The simulator's own schema, so that the study reads it as it reads a real run.
        let mut rheo = suspension::output::RheologyRow::header();
        for f in &frames {
            let row = suspension::output::RheologyRow {
                strain: f.strain,
                shear_rate: f.shear_rate,
                stress: f.stress,
                viscosity: f.stress / f.shear_rate,
                n1: 0.0,
                n2: 0.0,
                pressure: 0.0,
                contacts: f.interactions.len(),
                frictional_contacts: 0,
                max_overlap: 0.0,
                dt: 0.0,
                mean_overlap: 0.0,
                time: 0.0,
            };
            rheo.push_str(&row.to_line());
        }
        let path = run_dir.join(suspension::output::RHEOLOGY_FILE);
        crate::network::write_atomic(&path, rheo.as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?;
        let _ = std::fs::remove_file(partial);
        Ok(match jam {
            Some(strain) => SimOutcome::Jammed { strain },
            None => SimOutcome::Finished,
        })
    }
}

/// Frames of a synthetic run of `point` (deterministic in the point's seed).
pub fn synthetic_frames(point: &StatePoint, settings: &SweepSettings) -> Vec<Frame> {
    let mut rng = ChaCha8Rng::seed_from_u64(point.seed);
    let n = point.particles.max(2);
    let dim = point.dim;
    let per_side = (n as f64).powf(1.0 / dim as f64).ceil() as usize;
    let spacing = 2.2;
    let l = per_side as f64 * spacing;
    let lengths = if dim == 2 { [l, l, 0.0] } else { [l, l, l] };
    let frames_count = ((settings.strain / settings.frame_every).round() as usize).max(1) + 1;
    let mut out = Vec::with_capacity(frames_count);
    for fidx in 0..frames_count {
        let strain = fidx as f64 * settings.frame_every;
        let bx = if dim == 2 {
            PeriodicBox::new_2d(l, l)
        } else {
            PeriodicBox::new_3d(l, l, l)
        }
        .and_then(|b| b.with_strain(strain))
        .expect("positive box lengths");
        let mut positions = Vec::with_capacity(n);
        for k in 0..n {
            let (ix, iy, iz) = (
                k % per_side,
                (k / per_side) % per_side,
                k / (per_side * per_side),
            );
            let mut p = [
                (ix as f64 + 0.5) * spacing + rng.gen_range(-0.3..0.3),
                (iy as f64 + 0.5) * spacing + rng.gen_range(-0.3..0.3),
                0.0,
            ];
            if dim == 3 {
                p[2] = (iz as f64 + 0.5) * spacing + rng.gen_range(-0.3..0.3);
            }
            positions.push(bx.wrap(p).0);
        }
        let mut interactions = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let (r, shift) = bx.minimum_image(positions[i], positions[j]);
                let d = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
                if d > 2.9 {
                    continue;
                }
                let f: f64 = rng.gen_range(0.0..2.0) * point.stress.max(0.01);
                let kind = if d > 2.5 {
                    InteractionKind::Lubrication
                } else if f > 1.0 {
                    InteractionKind::Frictional
                } else {
                    InteractionKind::Frictionless
                };
                let fn_total = if kind == InteractionKind::Lubrication {
                    0.0
                } else {
                    f
                };
                interactions.push(Interaction {
                    i,
                    j,
                    kind,
                    sliding: rng.gen_bool(0.2),
                    fn_total,
                    fn_spring: fn_total,
                    ft: 0.3 * fn_total,
                    shift,
                });
            }
        }
        out.push(Frame {
            dim,
            strain,
            shear_offset: bx.shear_offset(),
            box_lengths: lengths,
            shear_rate: point.stress / (10.0 + point.stress),
            stress: point.stress,
            radii: vec![1.0; n],
            positions,
            interactions,
        });
    }
    out
}
