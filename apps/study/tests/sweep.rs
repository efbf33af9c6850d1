//! Sweep machinery end to end with the synthetic stand-in simulator: manifest, per-point
//! folders and markers, resumption after a failed (killed) attempt, every network file.

use study::network::files;
use study::sweep::{grid, PointOutcome, PointStatus, Sweep, SweepError, SweepSettings};
use study::synthetic::SyntheticSimulator;

fn settings() -> SweepSettings {
    SweepSettings {
        strain: 0.3,
        frame_every: 0.1,
        fidelity: "synthetic".into(),
        transient: 0.1,
        triangles: false,
        seed: 7,
        disp_max: None,
    }
}

#[test]
fn a_tiny_sweep_resumes_and_writes_every_file() {
    let dir = tempfile::tempdir().unwrap();
    let states = grid(&[2], &[0.78], &[1.0, 10.0], &[16]);
    let sweep = Sweep::create_or_extend(dir.path(), "test", settings(), &states).unwrap();
    assert_eq!(sweep.manifest.points.len(), 2);

    // First attempt: every point is "killed" half-way.
    let flaky = SyntheticSimulator { fail_first: true };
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
