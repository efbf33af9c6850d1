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
    // Each reason names the points by stress and why (the archive keeps no frames), and says
    // its cause once (a message that quotes its cause is not repeated).
    assert!(
        missing.contains("σ̃ = 1 (its frames were not kept)")
            && missing.contains("σ̃ = 1 (its diagrams were not kept)"),
        "{missing}"
    );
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

/// A point killed part-way is parked (its checkpoint and rows, without frames). A campaign
/// continued from the archive after its working folder is lost resumes it: η_r equal to the
/// uninterrupted run's (every row kept), the network over the frames written after the
/// checkpoint only. Once it has ended, the next archive holds no run data for it.
#[test]
fn a_killed_point_is_parked_and_finished_from_the_archive() {
    use study::network::{files, read_averages};
    use study::simulator::{suspension_config, SuspensionSimulator};
    let tmp = tempfile::tempdir().unwrap();
    let settings = SweepSettings {
        strain: 0.7,
        frame_every: 0.01,
        fidelity: suspension::Fidelity::Drag,
        transient: 0.1,
        triangles: false,
        seed: 3,
        disp_max: None,
        tolerance: None,
        force_scale: Default::default(),
        integrator: Default::default(),
    };
    let states = grid(&[2], &[0.7], &[1.0], &[40]);
    let make = |name: &str| {
        Sweep::create_or_extend(
            &tmp.path().join(name).join("sweep-2d"),
            "test",
            settings.clone(),
            &states,
        )
        .unwrap()
    };
    let averages = |sweep: &Sweep| {
        read_averages(
            &sweep
                .point_dir(&sweep.manifest.points[0])
                .join("network")
                .join(files::AVERAGES_JSON),
        )
        .unwrap()
    };
    // The uninterrupted run, through the same sweep pipeline.
    let whole = make("whole");
    let p = whole.manifest.points[0].clone();
    let cfg = suspension_config(&p, &settings).unwrap();
    let quiet = suspension::RunOptions {
        progress: false,
        ..Default::default()
    };
    let total = suspension::run_with(&cfg, whole.run_folder(&p).path(), &quiet)
        .unwrap()
        .steps;
    whole.run_all(&SuspensionSimulator, 1).unwrap();
    let whole_avg = averages(&whole);

    // The same point stopped by a guard after its first chunk (50 frames): resumable.
    let campaign = make("campaign");
    let stopped = suspension::run_with(
        &cfg,
        campaign.run_folder(&p).path(),
        &suspension::RunOptions {
            max_steps: Some(total * 4 / 5),
            ..quiet
        },
    )
    .unwrap();
    assert_eq!(stopped.outcome, suspension::RunOutcome::Stopped);
    assert_eq!(campaign.status(&p), PointStatus::Partial);

    let archived = tmp.path().join("archive");
    let s = archive(&tmp.path().join("campaign"), &archived).unwrap();
    assert_eq!((s.points, s.parked), (0, 1), "{s:?}");
    let parked = archived
        .join("sweep-2d/points")
        .join(p.dir_name())
        .join("sim");
    for f in [
        "run.toml",
        "checkpoint.bin",
        "rheology.csv",
        "frames/LOST-PREFIX",
    ] {
        assert!(parked.join(f).is_file(), "{f}");
    }
    assert!(
        !parked.join("frames/particles").exists(),
        "no frames parked"
    );
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_study"))
        .arg("status")
        .arg(&archived)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&status.stdout);
    assert!(
        text.contains("parked (resumes from strain 0.") && text.contains("were not archived"),
        "{text}"
    );

    // The working folder is lost; the campaign continues from a copy of the archive.
    let restored = tmp.path().join("restored");
    copy_tree(&archived, &restored);
    let cont = Sweep::open(&restored.join("sweep-2d")).unwrap();
    let rep = cont.run_all(&SuspensionSimulator, 1).unwrap();
    assert_eq!(rep.outcomes, vec![(0, PointOutcome::Resumed)]);
    assert_eq!(cont.status(&p), PointStatus::Done);
    let avg = averages(&cont);
    let eta = |a: &study::network::Averages| a.rheology.as_ref().and_then(|r| r.eta_r).unwrap();
    assert_eq!(
        eta(&avg),
        eta(&whole_avg),
        "every rheology row survives the park"
    );
    let frames = |a: &study::network::Averages| a.conventions[0].frames;
    assert!(
        0 < frames(&avg) && frames(&avg) < frames(&whole_avg) - 30,
        "{} frames after the checkpoint, {} in the whole run",
        frames(&avg),
        frames(&whole_avg)
    );

    // Archived again once ended: the parked run data goes.
    let s = archive(&restored, &archived).unwrap();
    assert_eq!((s.points, s.parked), (1, 0), "{s:?}");
    assert!(!parked.exists());
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let (src, dst) = (e.path(), to.join(e.file_name()));
        if src.is_dir() {
            copy_tree(&src, &dst);
        } else {
            std::fs::copy(&src, &dst).unwrap();
        }
    }
}
