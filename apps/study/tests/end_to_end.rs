//! A tiny sweep through the real simulator, end to end: two stresses, tiny N, short strain;
//! one point is "killed" part-way first (a bounded run) and must be resumed; then the report.

use study::network::files;
use study::report::make_report;
use study::simulator::{suspension_config, SuspensionSimulator};
use study::sweep::{grid, PointOutcome, PointStatus, Sweep, SweepSettings};

#[test]
fn a_tiny_real_sweep_produces_every_file_and_resumes_a_killed_run() {
    let dir = tempfile::tempdir().unwrap();
    let settings = SweepSettings {
        strain: 0.1,
        frame_every: 0.05,
        fidelity: "drag".into(),
        transient: 0.0,
        triangles: false,
        seed: 11,
        disp_max: None,
    };
    let sweep = Sweep::create_or_extend(
        dir.path(),
        "test",
        settings.clone(),
        &grid(&[2], &[0.7], &[1.0, 10.0], &[40]),
    )
    .unwrap();
    // Kill point 1 part-way: a bounded run leaves a partial folder behind.
    let p1 = &sweep.manifest.points[1];
    let sim_dir = sweep.point_dir(p1).join("sim");
    let cfg = suspension_config(p1, &settings).unwrap();
    let partial = suspension::run_with(
        &cfg,
        &sim_dir,
        &suspension::RunOptions {
            progress: false,
            stop_after_steps: Some(20),
            ..Default::default()
        },
    );
    let _ = partial; // stopped early (error or unfinished summary), either way not finished
    assert_eq!(sweep.status(p1), PointStatus::Partial);

    let rep = sweep.run_all(&SuspensionSimulator, 2).unwrap();
    assert_eq!(
        rep.outcomes,
        vec![(0, PointOutcome::Ran), (1, PointOutcome::Resumed)]
    );
    for p in &sweep.manifest.points {
        assert_eq!(sweep.status(p), PointStatus::Done);
        let d = sweep.point_dir(p);
        assert!(d.join("sim/run.toml").is_file());
        assert!(d.join("sim/rheology.csv").is_file());
        for f in [
            files::PERSISTENCE,
            files::BETTI,
            files::DIAGRAMS,
            files::AVERAGES_JSON,
            files::AVERAGES_CSV,
            files::BETTI_MEAN,
            files::METADATA,
        ] {
            assert!(
                d.join("network").join(f).is_file(),
                "{f} missing in {}",
                d.display()
            );
        }
        let csv = std::fs::read_to_string(d.join("network").join(files::PERSISTENCE)).unwrap();
        // Frames at strain 0, 0.05, 0.1 (or as many as the run wrote), two conventions each.
        let rows = csv.lines().count() - 1;
        assert!(rows >= 4 && rows.is_multiple_of(2), "{rows} rows");
    }
    assert!(dir.path().join("summary.csv").is_file());
    let report = make_report(dir.path()).unwrap();
    assert!(report.dir.join("report.md").is_file());
    assert!(report.dir.join("fig4_total_persistence.png").is_file());
    let md = std::fs::read_to_string(report.dir.join("report.md")).unwrap();
    assert!(
        md.contains("fidelity `drag`"),
        "the report names the fidelity"
    );
}
