//! `study archive`: the ended points of a synthetic campaign without their frames, a copy that
//! the report reads as it reads the original and that a rerun continues without redoing them.

use std::path::Path;
use study::archive::archive;
use study::report::make_report;
use study::sweep::SweepSettings;
use study::sweep::{grid, PointOutcome, PointStatus, SimOutcome, Simulator, StatePoint, Sweep};
use study::synthetic::SyntheticSimulator;

fn settings() -> SweepSettings {
    SweepSettings {
        strain: 0.4,
        frame_every: 0.1,
        fidelity: suspension::Fidelity::Drag,
        transient: 0.1,
        triangles: false,
        seed: 5,
        disp_max: None,
        tolerance: None,
        force_scale: Default::default(),
        integrator: Default::default(),
    }
}

/// A simulator that must not be called: every archived point is complete.
struct MustNotRun;
impl Simulator for MustNotRun {
    fn describe(&self, _: &SweepSettings) -> String {
        "must not run".into()
    }
    fn run(
        &self,
        point: &StatePoint,
        _: &SweepSettings,
        _: &Path,
        _: &(dyn Fn(f64) + Sync),
    ) -> anyhow::Result<SimOutcome> {
        anyhow::bail!("point {} was simulated again", point.dir_name())
    }
}

fn tree_bytes(dir: &Path) -> u64 {
    walk(dir).iter().map(|p| p.metadata().unwrap().len()).sum()
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn an_archive_reports_like_its_campaign_and_continues_it() {
    let tmp = tempfile::tempdir().unwrap();
    let campaign = tmp.path().join("campaign");
    let states = grid(&[2], &[0.78], &[1.0, 10.0, 30.0], &[25]);
    let sweep =
        Sweep::create_or_extend(&campaign.join("sweep-2d"), "test", settings(), &states).unwrap();
    let sim = SyntheticSimulator {
        jam_above: Some(20.0),
        ..Default::default()
    };
    sweep.run_all(&sim, 1).unwrap();
    // A point added later and not yet run: not archived.
    let more = grid(&[2], &[0.78], &[3.0], &[25]);
    let sweep =
        Sweep::create_or_extend(&campaign.join("sweep-2d"), "test", settings(), &more).unwrap();
    assert_eq!(sweep.manifest.points.len(), 4);

    let copy = tmp.path().join("archive");
    let s = archive(&campaign, &copy).unwrap();
    assert_eq!((s.sweeps, s.points), (1, 3), "{s:?}");
    let files = walk(&copy);
    assert!(
        files
            .iter()
            .all(|p| !p.components().any(|c| c.as_os_str() == "sim")),
        "no raw run data in the archive: {files:?}"
    );
    assert!(tree_bytes(&copy) < tree_bytes(&campaign) / 2);

    // The report's table is the campaign's, row for row; only the raw-data figures are missing.
    let orig = make_report(&campaign).unwrap();
    let from_copy = make_report(&copy).unwrap();
    let table = |d: &Path| std::fs::read_to_string(d.join("points.csv")).unwrap();
    assert_eq!(table(&orig.dir), table(&from_copy.dir));
    assert_eq!(
        table(&orig.dir).lines().count(),
        1 + 3,
        "two finished, one jammed"
    );
    let missing = from_copy.missing.join("\n");
    assert!(
        missing.contains("Figures 2–3") && missing.contains("Figure 5"),
        "{missing}"
    );
    assert!(
        !missing.contains("Figure 4") && !missing.contains("Figure 7"),
        "{missing}"
    );
    // Each reason says its cause once (a message that quotes its cause is not repeated).
    assert!(missing.contains("(os error"), "{missing}");
    for line in &from_copy.missing {
        assert!(line.matches("(os error").count() <= 1, "{line}");
    }

    // Continuing from the archive redoes no archived point; the unrun one stays to do.
    let cont = Sweep::open(&copy.join("sweep-2d")).unwrap();
    for (k, p) in cont.manifest.points.iter().enumerate() {
        let ended = matches!(cont.status(p), PointStatus::Done | PointStatus::Jammed(_));
        assert_eq!(ended, p.stress != 3.0, "{}", p.dir_name());
        if ended {
            let outcome = cont.run_point(k, &MustNotRun, &|_| {}).unwrap();
            assert_eq!(outcome, PointOutcome::AlreadyDone);
        } else {
            assert!(cont.run_point(k, &MustNotRun, &|_| {}).is_err());
        }
    }

    // A second archive of an unchanged campaign rewrites nothing.
    assert_eq!(archive(&campaign, &copy).unwrap().written, 0);
    // An archive inside its campaign (or the other way round) is refused.
    let err = archive(&campaign, &campaign.join("sweep-2d").join("copy")).unwrap_err();
    assert!(format!("{err}").contains("must not contain"), "{err}");
    let err = archive(&tmp.path().join("nothing"), &copy).unwrap_err();
    assert!(format!("{err}").contains("no sweep"), "{err}");
}
