//! Sweep machinery end to end with the synthetic stand-in simulator: manifest, per-point
//! folders and markers, resumption after a failed (killed) attempt, every network file.

use study::network::files;
use study::sweep::{grid, PointOutcome, PointStatus, Sweep, SweepError, SweepSettings};
use study::synthetic::SyntheticSimulator;

fn settings() -> SweepSettings {
    SweepSettings {
        strain: 0.3,
        frame_every: 0.1,
        fidelity: suspension::Fidelity::Drag,
        transient: 0.1,
        triangles: false,
        seed: 7,
        disp_max: None,
        tolerance: None,
        force_scale: Default::default(),
        integrator: Default::default(),
    }
}

#[test]
fn a_tiny_sweep_resumes_and_writes_every_file() {
    let dir = tempfile::tempdir().unwrap();
    let states = grid(&[2], &[0.78], &[1.0, 10.0], &[16]);
    let sweep = Sweep::create_or_extend(dir.path(), "test", settings(), &states).unwrap();
    assert_eq!(sweep.manifest.points.len(), 2);

    // First attempt: every point is "killed" half-way.
    let flaky = SyntheticSimulator {
        fail_first: true,
        ..Default::default()
    };
    match sweep.run_all(&flaky, 2) {
        Err(SweepError::Failures {
            failed: 2,
            total: 2,
            ..
        }) => {}
        other => panic!("expected two failures, got {other:?}"),
    }
    for p in &sweep.manifest.points {
        assert!(matches!(sweep.status(p), PointStatus::Failed(_)));
    }
    // Second attempt resumes both.
    let report = sweep.run_all(&flaky, 2).unwrap();
    assert_eq!(report.outcomes.len(), 2);
    assert!(report
        .outcomes
        .iter()
        .all(|(_, o)| *o == PointOutcome::Resumed));
    // Third: nothing to do.
    let again = Sweep::open(dir.path()).unwrap();
    let report = again.run_all(&flaky, 2).unwrap();
    assert_eq!(report.already_done, 2);
    assert!(report.outcomes.is_empty());
    assert_eq!(
        again.run_point(0, &flaky, &|_| {}).unwrap(),
        PointOutcome::AlreadyDone
    );

    for p in &again.manifest.points {
        assert_eq!(again.status(p), PointStatus::Done);
        let net = again.point_dir(p).join("network");
        for f in [
            files::PERSISTENCE,
            files::BETTI,
            files::DIAGRAMS,
            files::AVERAGES_JSON,
            files::AVERAGES_CSV,
            files::BETTI_MEAN,
            files::METADATA,
        ] {
            assert!(net.join(f).is_file(), "{} missing for {}", f, p.dir_name());
        }
        let csv = std::fs::read_to_string(net.join(files::PERSISTENCE)).unwrap();
        let mut lines = csv.lines();
        assert!(lines
            .next()
            .unwrap()
            .starts_with("frame,strain,boundary,edges,tau0,tau1"));
        // 4 frames (strain 0, 0.1, 0.2, 0.3) × 2 conventions.
        assert_eq!(lines.count(), 8);
        let meta = std::fs::read_to_string(net.join(files::METADATA)).unwrap();
        assert!(meta.contains("fn_total / frame.stress"));
    }
    let summary = std::fs::read_to_string(dir.path().join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 1 + 2 * 2);
}

#[test]
fn extending_a_sweep_keeps_indices_and_refuses_other_settings() {
    let dir = tempfile::tempdir().unwrap();
    let a = Sweep::create_or_extend(
        dir.path(),
        "t",
        settings(),
        &grid(&[2], &[0.78], &[1.0], &[16]),
    )
    .unwrap();
    let name0 = a.point_dir(&a.manifest.points[0]);
    let b = Sweep::create_or_extend(
        dir.path(),
        "t",
        settings(),
        &grid(&[2], &[0.78], &[10.0, 1.0], &[16]),
    )
    .unwrap();
    assert_eq!(b.manifest.points.len(), 2);
    assert_eq!(b.point_dir(&b.manifest.points[0]), name0);
    assert_eq!(b.manifest.points[1].stress, 10.0);
    let mut other = settings();
    other.strain = 5.0;
    let err = Sweep::create_or_extend(dir.path(), "t", other, &[]).unwrap_err();
    assert!(err.to_string().contains("other settings"), "{err}");
    assert!(matches!(
        b.run_point(9, &SyntheticSimulator::default(), &|_| {}),
        Err(SweepError::NoSuchPoint { index: 9, count: 2 })
    ));
}

#[test]
fn a_jammed_point_is_a_result_with_the_network_of_its_frames_before_the_jam() {
    let dir = tempfile::tempdir().unwrap();
    let states = grid(&[2], &[0.78], &[1.0, 10.0], &[16]);
    let sweep = Sweep::create_or_extend(dir.path(), "test", settings(), &states).unwrap();
    let sim = SyntheticSimulator {
        jam_above: Some(5.0),
        ..Default::default()
    };
    let report = sweep.run_all(&sim, 2).unwrap();
    assert_eq!(
        report.outcomes,
        vec![(0, PointOutcome::Ran), (1, PointOutcome::Jammed)]
    );
    let (flow, jam) = (&sweep.manifest.points[0], &sweep.manifest.points[1]);
    assert_eq!(sweep.status(flow), PointStatus::Done);
    assert_eq!(
        sweep.status(jam),
        PointStatus::Jammed("jammed at strain 0.15".into())
    );
    assert!(sweep.status(jam).is_complete());
    // Its one frame past the transient (strain 0.1; it jammed at 0.15) has a network.
    assert!(sweep
        .point_dir(jam)
        .join("network")
        .join(study::network::files::AVERAGES_JSON)
        .is_file());
    let done = std::fs::read_to_string(sweep.point_dir(jam).join("done")).unwrap();
    assert!(done.contains("network of the frames before it"), "{done}");
    // summary.csv: the flowing point per convention, the jammed one in one row, η_r inf.
    let summary = std::fs::read_to_string(dir.path().join("summary.csv")).unwrap();
    let header: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
    assert_eq!(header.last(), Some(&"outcome"));
    let rows: Vec<Vec<&str>> = summary
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 2 + 1);
    assert!(rows.iter().all(|r| r.len() == header.len()), "{summary}");
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let jammed: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == "1").collect();
    assert_eq!(jammed.len(), 1);
    assert_eq!(jammed[0][col("eta_r")], "inf");
    assert_eq!(jammed[0][col("outcome")], "jammed");
    assert_eq!(jammed[0][col("tau1_mean")], "");
    assert!(rows
        .iter()
        .filter(|r| r[0] == "0")
        .all(|r| r[col("outcome")] == "finished" && r[col("eta_r")] != "inf"));
    // Nothing is left to run. The report has the jammed point's network, never an η_r, and
    // says so; in points.csv it is a jammed row with η_r inf and its τ measured.
    let again = sweep.run_all(&sim, 1).unwrap();
    assert_eq!(again.already_done, 2);
    let (points, notes) = study::report::collect(dir.path()).unwrap();
    assert_eq!(points.len(), 2);
    let jammed = points.iter().find(|p| p.point.index == 1).unwrap();
    assert_eq!(jammed.jammed.as_deref(), Some("jammed at strain 0.15"));
    assert!(jammed
        .averages
        .rheology
        .as_ref()
        .is_none_or(|r| r.eta_r.is_none() && r.eta_r_err.is_none()));
    assert!(
        notes
            .iter()
            .any(|n| n.contains("jammed at strain 0.15") && n.contains("before the jam")),
        "{notes:?}"
    );
    let table = study::points::points_csv(&points, &study::points::jammed_points(dir.path()));
    let header: Vec<&str> = table.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = table.lines().nth(2).unwrap().split(',').collect();
    let at = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
    assert_eq!(
        (at("stress"), at("outcome"), at("eta_r")),
        ("10", "jammed", "inf")
    );
    assert!(!at("tau0_per_n_periodic").is_empty(), "{table}");
    assert_eq!(table.lines().count(), 1 + 2, "one row per point: {table}");
    // The flow curve marks where it jammed rather than ending silently at its last point.
    let rep = study::report::make_report(dir.path()).unwrap();
    let flow = rep.figures.iter().find(|f| f.number == "1").unwrap();
    assert!(
        flow.caption.contains("The 1 shear-jammed point(s)"),
        "{}",
        flow.caption
    );

    // Jammed before any frame past the transient: recorded, no network, out of the figures.
    let early = tempfile::tempdir().unwrap();
    let late = SweepSettings {
        transient: 0.2,
        ..settings()
    };
    let sweep = Sweep::create_or_extend(early.path(), "test", late, &states).unwrap();
    sweep.run_all(&sim, 1).unwrap();
    let jam = &sweep.manifest.points[1];
    assert!(sweep.status(jam).is_complete());
    assert!(!sweep.point_dir(jam).join("network").exists());
    let (points, notes) = study::report::collect(early.path()).unwrap();
    assert_eq!(points.len(), 1);
    assert!(
        notes
            .iter()
            .any(|n| n.contains("no frame past the transient")),
        "{notes:?}"
    );
    let table = study::points::points_csv(&points, &study::points::jammed_points(early.path()));
    assert_eq!(table.lines().count(), 1 + 2, "{table}");
}

#[test]
fn network_refuses_a_run_with_no_frame_past_the_transient_naming_its_folder() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    std::fs::create_dir_all(&run).unwrap();
    let point = study::sweep::StatePoint {
        index: 0,
        dim: 2,
        phi: 0.78,
        stress: 1.0,
        particles: 16,
        seed: 1,
    };
    use study::sweep::Simulator;
    SyntheticSimulator::default()
        .run(&point, &settings(), &run, &|_| {})
        .unwrap();
    let out = dir.path().join("net");
    let opts = study::network::NetworkOptions {
        transient: 0.5,
        progress: false,
        ..Default::default()
    };
    let e = study::network::run_network(&run, &out, &opts)
        .unwrap_err()
        .to_string();
    assert!(e.contains(&run.display().to_string()), "{e}");
    assert!(e.contains("no frame at or past the transient"), "{e}");
    assert!(e.contains("last frame is at strain 0.3"), "{e}");
    assert!(!out.exists(), "nothing is written");
    // The command says so and fails, rather than printing NaN averages.
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_study"))
        .args(["network", &run.display().to_string(), "--transient", "0.5"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success());
    assert!(err.contains("no frame at or past the transient"), "{err}");
    assert!(!String::from_utf8_lossy(&r.stdout).contains("NaN") && !err.contains("NaN"));
    // With a transient the frames reach, it runs.
    let opts = study::network::NetworkOptions {
        transient: 0.3,
        ..opts
    };
    let avg = study::network::run_network(&run, &out, &opts).unwrap();
    assert_eq!(avg.conventions[0].frames, 1);
}

/// Command-line choices are checked before anything runs, and errors are one line.
#[test]
fn the_command_line_refuses_zero_jobs_an_unknown_fidelity_and_prints_errors_on_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let study = |args: &[&str]| {
        let r = std::process::Command::new(env!("CARGO_BIN_EXE_study"))
            .args(args)
            .output()
            .unwrap();
        assert!(!r.status.success(), "{args:?} must fail");
        String::from_utf8_lossy(&r.stderr).into_owned()
    };
    let o = out.display().to_string();
    let sweep = ["sweep", "--phi", "0.78", "--stress", "1", "--out", &o];
    let err = study(&[&sweep[..], &["--jobs", "0"]].concat());
    assert!(
        err.contains("--jobs") && err.contains("at least 1"),
        "{err}"
    );
    let err = study(&[&sweep[..], &["--fidelity", "fast"]].concat());
    assert!(err.contains("fast") && err.contains("drag"), "{err}");
    let err = study(&[&sweep[..], &["--disp-max", "1e-3", "--tolerance", "0.003"]].concat());
    assert!(err.contains("--tolerance"), "{err}");
    assert!(!out.exists(), "a refused command writes nothing");
    // A failure past parsing: one line naming the command's error and its cause.
    let missing = tmp.path().join("no-such-run");
    let err = study(&["network", &missing.display().to_string()]);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.starts_with("study: ") && err.contains("no-such-run"),
        "{err}"
    );
}

#[test]
fn a_point_another_live_process_runs_is_left_to_it_and_run_once_its_lock_is_gone() {
    let dir = tempfile::tempdir().unwrap();
    let states = grid(&[2], &[0.78], &[1.0, 10.0], &[16]);
    let sweep = Sweep::create_or_extend(dir.path(), "test", settings(), &states).unwrap();
    let held = &sweep.manifest.points[0];
    let point_dir = sweep.point_dir(held);
    std::fs::create_dir_all(&point_dir).unwrap();
    // A lock as a live holder leaves it: this test's own process, just now.
    let lock = study::lock::PointLock::acquire(&point_dir).unwrap();
    let sim = SyntheticSimulator::default();
    let report = sweep.run_all(&sim, 2).unwrap();
    assert_eq!(report.busy, vec![0]);
    assert_eq!(report.outcomes, vec![(1, PointOutcome::Ran)]);
    assert_eq!(
        sweep.status(held),
        PointStatus::Pending,
        "nothing written into it"
    );
    match sweep.run_point(0, &sim, &|_| {}) {
        Err(SweepError::Busy {
            index: 0, holder, ..
        }) => {
            assert!(
                holder.contains(&format!("pid {}", std::process::id())),
                "{holder}"
            )
        }
        other => panic!("expected the point to be left to its holder, got {other:?}"),
    }
    drop(lock);
    let report = sweep.run_all(&sim, 2).unwrap();
    assert!(report.busy.is_empty());
    assert_eq!(report.outcomes, vec![(0, PointOutcome::Ran)]);
    assert!(
        !point_dir.join(study::lock::LOCK).exists(),
        "a run removes its lock when it ends"
    );
}
