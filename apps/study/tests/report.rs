//! The report from a tiny synthetic sweep: every figure the data allow, report.md, and the
//! missing list. (Synthetic frames: this tests the plumbing, not the physics.)

use study::report::{make_report, ReportSummary};
use study::sweep::{grid, Sweep, SweepSettings};
use study::synthetic::SyntheticSimulator;

/// The caption of figure `number` (e.g. "2a"); a missing figure fails with the missing list.
fn caption(rep: &ReportSummary, number: &str) -> String {
    rep.figures
        .iter()
        .find(|f| f.number == number)
        .unwrap_or_else(|| panic!("figure {number} missing: {:?}", rep.missing))
        .caption
        .clone()
}

/// The tiny sweeps' settings: `drag`, frames every 0.1 strain, no triangles.
fn drag_settings(strain: f64, transient: f64, seed: u64) -> SweepSettings {
    SweepSettings {
        strain,
        frame_every: 0.1,
        fidelity: suspension::Fidelity::Drag,
        transient,
        triangles: false,
        seed,
        disp_max: None,
        tolerance: None,
        force_scale: Default::default(),
        integrator: Default::default(),
    }
}

#[test]
fn report_of_a_tiny_sweep_has_every_figure() {
    let keep = std::env::var("STUDY_REPORT_DIR").ok();
    let tmp = tempfile::tempdir().unwrap();
    let dir = keep
        .as_ref()
        .map_or(tmp.path().to_path_buf(), std::path::PathBuf::from);
    let settings = drag_settings(0.4, 0.1, 3);
    let mut states = grid(&[2], &[0.78], &[1.0, 3.0, 10.0], &[36]);
    states.extend(grid(&[2], &[0.78], &[1.0, 10.0], &[16]));
    states.extend(grid(&[3], &[0.56], &[1.0, 10.0], &[27, 64]));
    let sweep = Sweep::create_or_extend(&dir.join("sweep"), "test", settings, &states).unwrap();
    sweep.run_all(&SyntheticSimulator::default(), 2).unwrap();
    let rep = make_report(&dir).unwrap();
    assert!(rep.missing.is_empty(), "{:?}", rep.missing);
    let numbers: Vec<&str> = rep.figures.iter().map(|f| f.number.as_str()).collect();
    for n in ["1", "2a", "2b", "3", "4", "5", "6", "7", "8", "9", "10"] {
        assert!(numbers.contains(&n), "figure {n} missing: {numbers:?}");
    }
    for f in &rep.figures {
        for ext in ["png", "svg"] {
            let p = rep.dir.join(format!("{}.{ext}", f.stem));
            assert!(p.is_file(), "{} missing", p.display());
        }
    }
    let md = std::fs::read_to_string(rep.dir.join("report.md")).unwrap();
    assert!(md.contains("![Figure 9](fig9_boundary.png)"));
    assert!(md.contains("SYNTHETIC"), "the report names the simulator");
    assert!(md.contains("Transient"));

    // points.csv: one row per state point, the campaign's columns, errors beside means.
    let table = std::fs::read_to_string(rep.dir.join("points.csv")).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for c in [
        "dim",
        "particles",
        "phi",
        "stress",
        "strain",
        "fidelity",
        "outcome",
        "eta_r",
        "eta_r_err",
        "frictional_fraction",
        "tau0_per_n_open",
        "tau0_per_n_open_err",
        "tau0_per_n_periodic",
        "tau0_per_n_periodic_err",
        "tau1_per_n_open",
        "tau1_per_n_open_err",
        "tau1_per_n_periodic",
        "tau1_per_n_periodic_err",
    ] {
        assert!(header.contains(&c), "column {c} missing from {header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 9, "{table}");
    // Both size groups get their boundary figure (the second's stem holds its φ).
    assert_eq!(
        numbers.iter().filter(|n| **n == "9").count(),
        2,
        "{numbers:?}"
    );
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    for r in &rows {
        assert!(r.len() >= header.len(), "{r:?}");
        let mean: f64 = r[col("tau0_per_n_periodic")].parse().unwrap();
        let err: f64 = r[col("tau0_per_n_periodic_err")].parse().unwrap();
        assert!(mean > 0.0 && err >= 0.0 && err < mean, "{r:?}");
    }
    assert_eq!(rows[0][col("dim")], "2");
    assert_eq!(rows[0][col("particles")], "16");
}

#[test]
fn report_without_sizes_or_rheology_says_what_is_missing() {
    let tmp = tempfile::tempdir().unwrap();
    let settings = drag_settings(0.2, 0.0, 3);
    let sweep = Sweep::create_or_extend(
        tmp.path(),
        "t",
        settings,
        &grid(&[3], &[0.56], &[1.0], &[27]),
    )
    .unwrap();
    sweep.run_all(&SyntheticSimulator::default(), 1).unwrap();
    let rep = make_report(tmp.path()).unwrap();
    let missing = rep.missing.join("\n");
    assert!(missing.contains("Figure 9"), "{missing}");
    // Without a 2D point, the network and density figures draw the 3D one, projected.
    for n in ["2a", "2b", "3", "5"] {
        assert!(
            rep.figures.iter().any(|f| f.number == n),
            "figure {n} not drawn from the 3D point; missing: {missing}"
        );
    }
    let network = rep.figures.iter().find(|f| f.number == "2a").unwrap();
    assert!(
        network.caption.contains("3D") && network.caption.contains("projected"),
        "{}",
        network.caption
    );
    let md = std::fs::read_to_string(rep.dir.join("report.md")).unwrap();
    assert!(md.contains("## Missing figures"));
}

/// Figures 2b and 3 draw the paper's one-frame state (2D φ_A = 0.76, σ̃ = 10) when it ran,
/// even where another group has more stresses; without it, the drawn group's largest stress.
#[test]
fn the_one_frame_figures_draw_the_papers_state_when_it_ran() {
    let tmp = tempfile::tempdir().unwrap();
    let mut states = grid(&[2], &[0.78], &[1.0, 3.0, 30.0], &[16]);
    states.extend(grid(&[2], &[0.76], &[10.0], &[16]));
    let sweep =
        Sweep::create_or_extend(tmp.path(), "t", drag_settings(0.2, 0.0, 4), &states).unwrap();
    sweep.run_all(&SyntheticSimulator::default(), 2).unwrap();
    let rep = make_report(tmp.path()).unwrap();
    let filtration = caption(&rep, "2b");
    assert!(
        filtration.contains("2D φ_A = 0.76, N = 16, σ̃ = 10,")
            && filtration.contains("the paper's state of its filtration figure"),
        "{filtration}"
    );
    // The network snapshots still show the group with the most stresses.
    assert!(
        caption(&rep, "2a").contains("φ_A = 0.78"),
        "{}",
        caption(&rep, "2a")
    );

    let other = tempfile::tempdir().unwrap();
    let sweep = Sweep::create_or_extend(
        other.path(),
        "t",
        drag_settings(0.2, 0.0, 4),
        &grid(&[2], &[0.78], &[1.0, 30.0], &[16]),
    )
    .unwrap();
    sweep.run_all(&SyntheticSimulator::default(), 2).unwrap();
    let rep = make_report(other.path()).unwrap();
    let filtration = &rep
        .figures
        .iter()
        .find(|f| f.number == "2b")
        .unwrap()
        .caption;
    assert!(
        filtration.contains("σ̃ = 30,") && filtration.contains("has no frames here"),
        "{filtration}"
    );
}

/// With the paper's jamming state among the points (3D φ = 0.57, σ̃ = 100), figure 7 also fits
/// the law with τ1^J/N fixed at the value measured there, per convention.
#[test]
fn figure_7_fits_at_the_measured_jamming_value_when_the_jamming_state_ran() {
    let tmp = tempfile::tempdir().unwrap();
    let settings = drag_settings(0.3, 0.1, 5);
    let states = grid(&[3], &[0.56, 0.57], &[1.0, 10.0, 100.0], &[27]);
    let sweep =
        Sweep::create_or_extend(&tmp.path().join("sweep"), "test", settings, &states).unwrap();
    sweep.run_all(&SyntheticSimulator::default(), 2).unwrap();
    let rep = make_report(tmp.path()).unwrap();
    let fig7 = rep.figures.iter().find(|f| f.number == "7").unwrap();
    for b in ["open", "periodic"] {
        let phrase = format!("3D {b} with τ1^J/N fixed at its measured");
        assert!(
            fig7.caption.contains(&phrase),
            "{phrase:?} missing: {}",
            fig7.caption
        );
    }
    assert!(
        fig7.caption.contains("φ = 0.57 at σ̃ = 100"),
        "{}",
        fig7.caption
    );
    assert!(
        !fig7.caption.contains("  "),
        "no run of spaces: {}",
        fig7.caption
    );
}

/// A point archived without its frames and diagrams (its averages kept) is left out of the
/// figures that draw frames or diagrams, and their captions name it; the rest still draw.
#[test]
fn a_point_without_frames_is_left_out_of_the_drawn_figures_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = Sweep::create_or_extend(
        tmp.path(),
        "t",
        drag_settings(0.2, 0.0, 4),
        &grid(&[2], &[0.78], &[1.0, 3.0, 30.0], &[16]),
    )
    .unwrap();
    sweep.run_all(&SyntheticSimulator::default(), 2).unwrap();
    let points = tmp.path().join("points");
    let stripped = std::fs::read_dir(&points)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.file_name().unwrap().to_string_lossy().ends_with("-s3"))
        .expect("the σ̃ = 3 point");
    std::fs::remove_dir_all(stripped.join("sim")).unwrap();
    std::fs::remove_file(stripped.join("network").join("diagrams.jsonl")).unwrap();

    let rep = make_report(tmp.path()).unwrap();
    for n in ["2a", "5"] {
        let c = caption(&rep, n);
        assert!(
            c.contains("Left out, not readable here: σ̃ = 3 (its"),
            "figure {n}: {c}"
        );
        assert!(!c.contains("σ̃ = 1 (") && !c.contains("σ̃ = 30 ("), "{c}");
    }
    assert!(
        caption(&rep, "2a").contains("at 2 stresses"),
        "{}",
        caption(&rep, "2a")
    );
    assert!(
        caption(&rep, "2b").contains("σ̃ = 30,"),
        "{}",
        caption(&rep, "2b")
    );
    assert!(rep.figures.iter().any(|f| f.number == "3"));
    assert!(
        rep.missing.iter().all(|m| m.starts_with("Figure 9")),
        "{:?}",
        rep.missing
    );

    // With no point left to draw, the figures are missing, and the list says why by stress.
    for e in std::fs::read_dir(&points).unwrap() {
        let p = e.unwrap().path();
        let _ = std::fs::remove_dir_all(p.join("sim"));
        let _ = std::fs::remove_file(p.join("network").join("diagrams.jsonl"));
    }
    let rep = make_report(tmp.path()).unwrap();
    let missing = rep.missing.join("\n");
    for what in ["Figures 2–3", "Figure 5"] {
        let line = rep
            .missing
            .iter()
            .find(|m| m.starts_with(what))
            .unwrap_or_else(|| panic!("{what} not in {missing}"));
        assert!(
            line.contains("σ̃ = 1 (its") && line.contains("σ̃ = 30 (its"),
            "{line}"
        );
        assert!(!line.contains(&tmp.path().display().to_string()), "{line}");
    }
}
