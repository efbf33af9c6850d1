//! `study tradeoff --paired`: the variants compared from the same states.
//!
//! In the thickened state one run's η_r swings by ±30 % from one 0.1 strain to the next, so
//! two independent runs of a few strain units differ by their spread, not by their settings.
//! Here one run of the reference variant is sheared past the transient; from each of a few
//! states along it (every `spacing` strain) every variant is sheared `settle` strain (to
//! relax from the reference's state into its own: a different stiffness or fidelity starts
//! far from it), then measured over `window` strain: η_r = σ̃ Δt / Δγ and τ1/N (periodic
//! quotient) averaged over the window's frames. Over windows shorter than the trajectories
//! take to part, the variants see the same particles, so the window-by-window differences
//! from the reference measure the settings, not the chaos.
//!
//! Layout: `DIR/paired-windows.csv` (one row per stress, window and variant) and
//! `DIR/paired.md` (the paired differences), both rewritten after every window: a killed run
//! resumes at its first missing window, re-shearing the deterministic reference run to reach
//! it; `DIR/paired-settings.txt` keeps windows of other settings from mixing in.

use crate::analysis::library_options;
use crate::convert::frame_graph;
use crate::stats::Stat;
use crate::tradeoff::{variant_config, Scene, Variant, REFERENCE};
use anyhow::{anyhow, Context as _};
use graph_persistence::{persistence, Boundary};
use std::fmt::Write as _;
use std::path::Path;
use suspension::{Dim2, Dim3, Event, Guards, JamWatch, Simulation, Space, Stop};

/// Where the windows are.
#[derive(Clone, Debug, PartialEq)]
pub struct Windows {
    /// How many.
    pub count: usize,
    /// Strain measured in each.
    pub window: f64,
    /// Strain of the reference run between window starts.
    pub spacing: f64,
    /// Strain every variant shears before its window.
    pub settle: f64,
}

/// What one variant measured in one window.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowRow {
    /// Imposed stress.
    pub stress: f64,
    /// Window index.
    pub window: usize,
    /// Strain of the reference run where the window starts.
    pub start: f64,
    /// Variant name.
    pub variant: String,
    /// σ̃ Δt / Δγ over the window.
    pub eta_r: f64,
    /// Mean τ1/N of the window's frames (periodic quotient).
    pub tau1_per_n: f64,
    /// Frames in the window.
    pub frames: usize,
    /// Steps over settle and window.
    pub steps: u64,
    /// Wall seconds over settle and window (frame analysis not counted).
    pub seconds: f64,
}

const CSV_FILE: &str = "paired-windows.csv";
const HEADER: &str = "stress,window,start_strain,variant,eta_r,tau1_per_n,frames,steps,seconds";

/// Runs the paired windows of every stress (resuming from `DIR/paired-windows.csv`), writing
/// the CSV and `paired.md` after every window (and the table once more at the end, for a
/// rerun that had nothing left to run). `log` gets one line per window.
pub fn run_paired(
    scene: &Scene,
    variants: &[Variant],
    windows: &Windows,
    out: &Path,
    log: &mut dyn FnMut(&str),
) -> anyhow::Result<Vec<WindowRow>> {
    let Some(reference) = variants.iter().find(|v| v.name == REFERENCE) else {
        return Err(anyhow!(
            "the variants must include the reference `{REFERENCE}`"
        ));
    };
    for (what, v) in [
        ("window", windows.window),
        ("spacing", windows.spacing),
        ("frame_every", scene.frame_every),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(anyhow!("paired windows: `{what}` must be > 0, got {v}"));
        }
    }
    if !(windows.settle.is_finite() && windows.settle >= 0.0) || windows.count == 0 {
        return Err(anyhow!(
            "paired windows: need at least one window and a settle ≥ 0, got {} and {}",
            windows.count,
            windows.settle
        ));
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    // The windows on disk are reused only under the settings that made them (more windows,
    // stresses or variants may be added: they start from the same states).
    let settings = format!(
        "{}D N={} phi={} seed={} transient={} frame_every={} window={} spacing={} settle={}\n",
        scene.dim,
        scene.particles,
        scene.phi,
        scene.seed,
        scene.transient,
        scene.frame_every,
        windows.window,
        windows.spacing,
        windows.settle
    );
    let settings_path = out.join("paired-settings.txt");
    match std::fs::read_to_string(&settings_path) {
        Ok(old) if old != settings => {
            return Err(anyhow!(
                "{} holds windows of other settings ({}), not {}: choose another folder",
                out.display(),
                old.trim(),
                settings.trim()
            ))
        }
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            crate::network::write_text(&settings_path, &settings)?
        }
        Err(e) => {
            return Err(
                anyhow::Error::new(e).context(format!("cannot read {}", settings_path.display()))
            )
        }
    }
    let csv_path = out.join(CSV_FILE);
    let md_path = out.join("paired.md");
    let mut rows = if csv_path.exists() {
        read_rows(&csv_path)?
    } else {
        Vec::new()
    };
    // Every configuration runs to the last window's end (`Scene::strain` is not used here).
    let scene = &Scene {
        strain: scene.transient
            + windows.spacing * windows.count as f64
            + windows.settle
            + windows.window,
        ..scene.clone()
    };
    for &stress in &scene.stresses {
        let base = variant_config(scene, stress, reference)?;
        let mut on_window = |new: Vec<WindowRow>, rows_so_far: &mut Vec<WindowRow>| {
            let w = &new[0];
            let mut line = format!("σ̃ = {stress} window {} (strain {:.2}):", w.window, w.start);
            for r in &new {
                let _ = write!(
                    line,
                    " {} η_r {:.1} τ1/N {:.4};",
                    r.variant, r.eta_r, r.tau1_per_n
                );
            }
            log(&line);
            rows_so_far.extend(new);
            // Both rewritten after every window: a run stopped part-way has its table so far.
            let md = report(scene, windows, variants, rows_so_far);
            for (path, text) in [(&csv_path, rows_csv(rows_so_far)), (&md_path, md)] {
                crate::network::write_text(path, &text)?;
            }
            Ok(())
        };
        let paired_at_dim = if scene.dim == 2 {
            paired_at::<Dim2>
        } else {
            paired_at::<Dim3>
        };
        paired_at_dim(
            scene,
            stress,
            &base,
            variants,
            windows,
            &mut rows,
            &mut on_window,
        )?;
    }
    let md = report(scene, windows, variants, &rows);
    crate::network::write_text(&md_path, &md)?;
    Ok(rows)
}

type OnWindow<'a> = dyn FnMut(Vec<WindowRow>, &mut Vec<WindowRow>) -> anyhow::Result<()> + 'a;

fn paired_at<S: Space>(
    scene: &Scene,
    stress: f64,
    base_config: &suspension::Config,
    variants: &[Variant],
    windows: &Windows,
    rows: &mut Vec<WindowRow>,
    on_window: &mut OnWindow<'_>,
) -> anyhow::Result<()> {
    let fail = |e: suspension::SimError| anyhow::Error::new(e).context(format!("σ̃ = {stress}"));
    let mut base = Simulation::<S>::new(base_config).map_err(fail)?;
    shear(&mut base, scene.transient, f64::INFINITY, &mut |_| Ok(()))?;
    for w in 0..windows.count {
        let start = base.strain();
        let todo: Vec<&Variant> = variants
            .iter()
            .filter(|v| {
                !rows
                    .iter()
                    .any(|r| r.stress == stress && r.window == w && r.variant == v.name)
            })
            .collect();
        let mut new = Vec::new();
        for v in todo {
            let config = variant_config(scene, stress, v)?;
            let mut sim = base.branch(&config).map_err(fail)?;
            new.push(measure(
                &mut sim, scene, stress, w, start, &v.name, windows,
            )?);
        }
        if !new.is_empty() {
            on_window(new, rows)?;
        }
        if w + 1 < windows.count {
            shear(
                &mut base,
                start + windows.spacing,
                f64::INFINITY,
                &mut |_| Ok(()),
            )?;
        }
    }
    Ok(())
}

/// Settles, then measures one window of one variant.
fn measure<S: Space>(
    sim: &mut Simulation<S>,
    scene: &Scene,
    stress: f64,
    window: usize,
    start: f64,
    variant: &str,
    windows: &Windows,
) -> anyhow::Result<WindowRow> {
    let clock = std::time::Instant::now();
    let steps0 = sim.steps();
    let mut analysing = std::time::Duration::ZERO;
    shear(sim, start + windows.settle, f64::INFINITY, &mut |_| Ok(()))?;
    let (g0, t0) = (sim.strain(), sim.time());
    let mut taus = Vec::new();
    let particles = sim.radii().len().max(1) as f64;
    shear(sim, g0 + windows.window, scene.frame_every, &mut |s| {
        let t = std::time::Instant::now();
        // Only the periodic quotient is compared, so only it is computed.
        let (graph, _) = frame_graph(&s.frame())?;
        let p = persistence(&graph, &library_options(Boundary::Periodic, false))?;
        taus.push(p.total_persistence(1) / particles);
        analysing += t.elapsed();
        Ok(())
    })?;
    Ok(WindowRow {
        stress,
        window,
        start,
        variant: variant.to_string(),
        eta_r: stress * (sim.time() - t0) / (sim.strain() - g0),
        tau1_per_n: taus.iter().sum::<f64>() / taus.len().max(1) as f64,
        frames: taus.len(),
        steps: sim.steps() - steps0,
        seconds: (clock.elapsed() - analysing).as_secs_f64(),
    })
}

/// Shears to strain `end` ([`Simulation::advance_to`], by the configured integrator);
/// `frame` sees the computed state at every multiple of `every` past the start and at the
/// end when `every` is finite. A state that shear-jams (the simulator's jamming test) is an
/// error: under stress control it would never reach `end`.
fn shear<S: Space>(
    sim: &mut Simulation<S>,
    end: f64,
    every: f64,
    frame: &mut dyn FnMut(&Simulation<S>) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let first = Some(sim.strain() + every).filter(|f| f.is_finite());
    let frames = std::iter::successors(first, |f| Some(f + every));
    let mut guards = Guards {
        jam: JamWatch::new(sim.config(), None),
        ..Guards::default()
    };
    // Whether the state last computed was a frame.
    let mut framed = false;
    let stop = sim
        .advance_to(end, frames, &mut guards, |s, event| {
            match event {
                Event::Computed => framed = false,
                Event::Frame => {
                    framed = true;
                    frame(s)?;
                }
                Event::Stepped { .. } => {}
            }
            Ok::<(), Box<dyn std::error::Error + Send + Sync>>(())
        })
        .map_err(|e| anyhow!(e))?;
    if stop == Stop::Jammed {
        return Err(anyhow!(
            "jammed at strain {:.4} (η_r infinite): the window cannot reach strain {end}",
            sim.strain()
        ));
    }
    if every.is_finite() && !framed {
        frame(sim)?;
    }
    Ok(())
}

fn rows_csv(rows: &[WindowRow]) -> String {
    let mut s = format!("{HEADER}\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            r.stress,
            r.window,
            r.start,
            r.variant,
            r.eta_r,
            r.tau1_per_n,
            r.frames,
            r.steps,
            r.seconds
        );
    }
    s
}

/// Reads `paired-windows.csv`, the table that [`run_paired`] resumes from; an error names the
/// line and the field.
pub fn read_rows(path: &Path) -> anyhow::Result<Vec<WindowRow>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    if lines.next() != Some(HEADER) {
        return Err(anyhow!(
            "{}: line 1 is not the header `{HEADER}`; move the file away to start over",
            path.display()
        ));
    }
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let bad = |what: &str| anyhow!("{}, line {}: {what}", path.display(), k + 2);
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 9 {
            return Err(bad(&format!("{} fields, expected 9", f.len())));
        }
        let num = |i: usize| {
            f[i].parse::<f64>()
                .map_err(|_| bad(&format!("field {} (`{}`) is not a number", i + 1, f[i])))
        };
        let int = |i: usize| {
            f[i].parse::<u64>()
                .map_err(|_| bad(&format!("field {} (`{}`) is not a count", i + 1, f[i])))
        };
        rows.push(WindowRow {
            stress: num(0)?,
            window: int(1)? as usize,
            start: num(2)?,
            variant: f[3].to_string(),
            eta_r: num(4)?,
            tau1_per_n: num(5)?,
            frames: int(6)? as usize,
            steps: int(7)?,
            seconds: num(8)?,
        });
    }
    Ok(rows)
}

/// Paired relative differences from the reference: (mean, standard error, median, windows).
pub fn paired_difference(pairs: &[(f64, f64)]) -> Option<(f64, f64, f64, usize)> {
    let d: Vec<f64> = pairs
        .iter()
        .filter(|p| p.1 != 0.0 && p.0.is_finite() && p.1.is_finite())
        .map(|&(v, r)| v / r - 1.0)
        .collect();
    let stat = Stat::of(d.iter().copied());
    let (Some(mean), Some(std)) = (stat.mean, stat.std) else {
        return None;
    };
    let n = d.len();
    let mut sorted = d;
    sorted.sort_by(f64::total_cmp);
    let median = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    };
    Some((mean, std / (n as f64).sqrt(), median, n))
}

fn report(scene: &Scene, windows: &Windows, variants: &[Variant], rows: &[WindowRow]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Paired windows: {}D, N = {}, φ = {}, seed {}; from {} states of the `{REFERENCE}` run \
         (every {} strain after {}), each variant shears {} strain to settle, then {} measured \
         (frames every {}). Differences are window by window against `{REFERENCE}` from the \
         same state: mean ± standard error, and the median (which a jamming-like event inside \
         one window does not carry). τ1/N on the periodic quotient.\n",
        scene.dim,
        scene.particles,
        scene.phi,
        scene.seed,
        windows.count,
        windows.spacing,
        scene.transient,
        windows.settle,
        windows.window,
        scene.frame_every
    );
    md.push_str(
        "| σ̃ | variant | windows | s/strain | steps/strain | η_r | η_r difference | median | \
         τ1/N | τ1/N difference | median |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let strain = windows.settle + windows.window;
    for &stress in &scene.stresses {
        let of = |name: &str| -> Vec<&WindowRow> {
            rows.iter()
                .filter(|r| r.stress == stress && r.variant == name)
                .collect()
        };
        let reference = of(REFERENCE);
        for v in variants {
            let mine = of(&v.name);
            if mine.is_empty() {
                continue;
            }
            let paired = |f: fn(&WindowRow) -> f64| -> Vec<(f64, f64)> {
                mine.iter()
                    .filter_map(|r| {
                        reference
                            .iter()
                            .find(|q| q.window == r.window)
                            .map(|q| (f(r), f(q)))
                    })
                    .collect()
            };
            let mean = |f: fn(&WindowRow) -> f64| {
                mine.iter().map(|r| f(r)).sum::<f64>() / mine.len() as f64
            };
            let show = |d: Option<(f64, f64, f64, usize)>| match d {
                Some((m, se, med, _)) => (
                    format!("{:+.2} % ± {:.2} %", 100.0 * m, 100.0 * se),
                    format!("{:+.2} %", 100.0 * med),
                ),
                None => ("–".into(), "–".into()),
            };
            let (eta, eta_med) = show(paired_difference(&paired(|r| r.eta_r)));
            let (tau, tau_med) = show(paired_difference(&paired(|r| r.tau1_per_n)));
            let _ = writeln!(
                md,
                "| {stress} | {} | {} | {:.1} | {:.0} | {:.2} | {eta} | {eta_med} | {:.4} | {tau} | \
                 {tau_med} |",
                v.name,
                mine.len(),
                mean(|r| r.seconds) / strain,
                mean(|r| r.steps as f64) / strain,
                mean(|r| r.eta_r),
                mean(|r| r.tau1_per_n),
            );
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tradeoff::default_variants;

    #[test]
    fn paired_difference_by_hand() {
        // Ratios 1.1, 0.9, 1.3: differences +0.1, −0.1, +0.3.
        let (m, se, med, n) =
            paired_difference(&[(11.0, 10.0), (9.0, 10.0), (13.0, 10.0)]).unwrap();
        assert!((m - 0.1).abs() < 1e-12);
        // Sample variance ((0)² + (0.2)² + (0.2)²) / 2 = 0.04; s.e. = sqrt(0.04 / 3).
        assert!((se - (0.04f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!((med - 0.1).abs() < 1e-12);
        assert_eq!(n, 3);
        assert_eq!(paired_difference(&[]), None);
    }

    #[test]
    fn a_variant_equal_to_the_reference_differs_by_nothing_and_a_rerun_resumes() {
        let dir = tempfile::tempdir().unwrap();
        let scene = Scene {
            dim: 2,
            particles: 40,
            phi: 0.7,
            stresses: vec![1.0],
            strain: 0.0,
            frame_every: 0.02,
            transient: 0.02,
            seed: 3,
        };
        let windows = Windows {
            count: 2,
            window: 0.04,
            spacing: 0.04,
            settle: 0.02,
        };
        let all = default_variants();
        let reference = all.iter().find(|v| v.name == REFERENCE).unwrap().clone();
        let twin = Variant {
            name: "twin".into(),
            ..reference.clone()
        };
        let drag = all.iter().find(|v| v.name == "drag-d1e-3").unwrap().clone();
        let variants = vec![reference, twin, drag];
        let mut lines = Vec::new();
        let rows = run_paired(&scene, &variants, &windows, dir.path(), &mut |l| {
            lines.push(l.to_string())
        })
        .unwrap();
        assert_eq!(rows.len(), 6);
        assert_eq!(lines.len(), 2, "one line per window");
        let get = |rows: &[WindowRow], name: &str, w: usize| {
            rows.iter()
                .find(|r| r.variant == name && r.window == w)
                .unwrap()
                .clone()
        };
        for w in 0..2 {
            let (r, t, d) = (
                get(&rows, REFERENCE, w),
                get(&rows, "twin", w),
                get(&rows, "drag-d1e-3", w),
            );
            // Every variant starts from the reference run's state, not from its neighbour's.
            assert_eq!(
                (t.eta_r, t.tau1_per_n, t.steps),
                (r.eta_r, r.tau1_per_n, r.steps)
            );
            assert_eq!(r.frames, 2, "frames at 0.02 and 0.04 into the window");
            assert!(r.eta_r > 1.0 && r.tau1_per_n.is_finite() && r.tau1_per_n >= 0.0);
            // Without lubrication the suspension flows more easily.
            assert!(d.eta_r < r.eta_r, "{d:?} vs {r:?}");
        }
        assert!(get(&rows, REFERENCE, 1).start > get(&rows, REFERENCE, 0).start);
        let md = std::fs::read_to_string(dir.path().join("paired.md")).unwrap();
        assert!(
            md.contains("| 1 | twin | 2 |") && md.contains("+0.00 % ± 0.00 %"),
            "{md}"
        );

        // Killed after the first window: the rerun computes the second again, identically.
        let csv_path = dir.path().join(CSV_FILE);
        let kept: Vec<WindowRow> = rows.iter().filter(|r| r.window == 0).cloned().collect();
        std::fs::write(&csv_path, rows_csv(&kept)).unwrap();
        let mut lines = Vec::new();
        let again = run_paired(&scene, &variants, &windows, dir.path(), &mut |l| {
            lines.push(l.to_string())
        })
        .unwrap();
        assert_eq!(lines.len(), 1, "only the missing window runs");
        for name in [REFERENCE, "twin", "drag-d1e-3"] {
            let (a, b) = (get(&again, name, 1), get(&rows, name, 1));
            assert_eq!(
                (a.eta_r, a.tau1_per_n, a.steps),
                (b.eta_r, b.tau1_per_n, b.steps)
            );
        }
        // Other settings in the same folder are refused, not mixed in.
        let other = Windows {
            settle: 0.0,
            ..windows.clone()
        };
        let e = format!(
            "{:#}",
            run_paired(&scene, &variants, &other, dir.path(), &mut |_| {}).unwrap_err()
        );
        assert!(
            e.contains("other settings") && e.contains("settle=0.02"),
            "{e}"
        );
        // A damaged file is refused with its line, not overwritten.
        std::fs::write(&csv_path, format!("{HEADER}\n1,0,0.02,x,abc,0,2,10,0.1\n")).unwrap();
        let e = format!(
            "{:#}",
            run_paired(&scene, &variants, &windows, dir.path(), &mut |_| {}).unwrap_err()
        );
        assert!(e.contains("line 2") && e.contains("`abc`"), "{e}");
    }
}
