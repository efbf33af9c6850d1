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
        fidelity: suspension::Fidelity::Drag,
        transient: 0.0,
        triangles: false,
        seed: 11,
        disp_max: None,
        tolerance: None,
        force_scale: Default::default(),
        integrator: Default::default(),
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

#[test]
fn a_real_point_that_jams_is_done_as_jammed_and_run_point_exits_zero() {
    // 2D φ_A = 0.82 (above frictional jamming) at σ̃ = 50 jams within a few hundredths of
    // strain under the real simulator; `run-point` (a Slurm task's command) records it.
    let dir = tempfile::tempdir().unwrap();
    let settings = SweepSettings {
        strain: 0.3,
        frame_every: 0.01,
        fidelity: suspension::Fidelity::Drag,
        transient: 0.0,
        triangles: false,
        seed: 1,
        disp_max: None,
        tolerance: None,
        force_scale: Default::default(),
        integrator: Default::default(),
    };
    let sweep = Sweep::create_or_extend(
        dir.path(),
        "test",
        settings,
        &grid(&[2], &[0.82], &[50.0], &[40]),
    )
    .unwrap();
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_study"))
        .arg("run-point")
        .arg(dir.path())
        .arg("0")
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let p = &sweep.manifest.points[0];
    match sweep.status(p) {
        PointStatus::Jammed(m) => assert!(m.starts_with("jammed at strain 0.0"), "{m}"),
        other => panic!("expected jammed, got {other:?}"),
    }
    assert!(suspension::is_over(&sweep.point_dir(p).join("sim")));
    // Run again: already done, nothing is simulated.
    assert_eq!(
        sweep.run_point(0, &SuspensionSimulator, &|_| {}).unwrap(),
        PointOutcome::AlreadyDone
    );
    sweep.write_summary().unwrap();
    let summary = std::fs::read_to_string(dir.path().join("summary.csv")).unwrap();
    assert!(
        summary.lines().nth(1).unwrap().ends_with(",inf,jammed"),
        "{summary}"
    );
}

#[test]
fn a_sweep_whose_transient_is_beyond_its_strain_is_refused_up_front() {
    let settings = SweepSettings {
        strain: 0.1,
        frame_every: 0.05,
        fidelity: suspension::Fidelity::Drag,
        transient: 1.0,
        triangles: false,
        seed: 1,
        disp_max: None,
        tolerance: None,
        force_scale: Default::default(),
        integrator: Default::default(),
    };
    let point = study::sweep::StatePoint {
        index: 0,
        dim: 2,
        phi: 0.7,
        stress: 1.0,
        particles: 40,
        seed: 1,
    };
    let e = suspension_config(&point, &settings)
        .unwrap_err()
        .to_string();
    assert!(e.contains("transient 1 is beyond the strain 0.1"), "{e}");
    let ok = SweepSettings {
        transient: 0.1,
        ..settings
    };
    assert!(suspension_config(&point, &ok).is_ok());
}

/// `network` reads a run one frame chunk at a time; the files must not depend on where the
/// chunks break: a run stored in chunks of 2 frames gives byte for byte the files of the same
/// frames analysed as one batch, and a folder with no frame past the transient is refused
/// leaving nothing behind.
#[test]
fn network_streams_chunks_into_the_files_of_the_whole_run() {
    let dir = tempfile::tempdir().unwrap();
    let run_dir = dir.path().join("run");
    let config = suspension::Config {
        dim: 2,
        particles: 40,
        phi: 0.7,
        stress: Some(10.0),
        strain: 0.1,
        frame_every: 0.01,
        frames_per_chunk: 2,
        transient: 0.0,
        fidelity: suspension::Fidelity::Drag,
        ..Default::default()
    };
    suspension::run(&config, &run_dir, false).unwrap();
    let chunks = suspension::frames_io::list_chunks(&run_dir.join("frames")).unwrap();
    assert!(chunks.len() >= 5, "{chunks:?}");
    let opts = study::network::NetworkOptions {
        transient: 0.05,
        ..Default::default()
    };
    let streamed = dir.path().join("streamed");
    let whole = dir.path().join("whole");
    study::network::run_network(&run_dir, &streamed, &opts).unwrap();
    let run = study::source::load_run(&run_dir).unwrap();
    assert_eq!(run.frames.len(), 11);
    let last = study::source::last_frame(&run_dir).unwrap();
    assert_eq!(
        last.strain, run.frames[10].strain,
        "the last chunk's last frame"
    );
    assert_eq!(last.interactions.len(), run.frames[10].interactions.len());
    study::network::analyse_and_write(&run, &whole, &opts).unwrap();
    for name in [
        files::PERSISTENCE,
        files::BETTI,
        files::DIAGRAMS,
        files::AVERAGES_JSON,
        files::AVERAGES_CSV,
        files::BETTI_MEAN,
        files::METADATA,
    ] {
        let (a, b) = (
            std::fs::read(streamed.join(name)).unwrap(),
            std::fs::read(whole.join(name)).unwrap(),
        );
        assert!(a == b, "{name} differs between chunked and whole reading");
    }
    let persistence = std::fs::read_to_string(streamed.join(files::PERSISTENCE)).unwrap();
    assert_eq!(
        persistence.lines().count(),
        1 + 2 * 11,
        "a row per frame and convention"
    );

    let refused = dir.path().join("refused");
    let late = study::network::NetworkOptions {
        transient: 5.0,
        ..Default::default()
    };
    let e = study::network::run_network(&run_dir, &refused, &late).unwrap_err();
    assert!(e.to_string().contains("transient"), "{e}");
    assert!(
        !refused.exists(),
        "a refused analysis leaves no folder behind"
    );
}
