//! `network` on LF_DEM output folders from the repository's test data (copied from the shared
//! sample by the simulator's I/O tests; nothing outside the repository is read).

use std::path::PathBuf;
use study::network::{files, run_network, NetworkOptions};
use study::source::{detect, load_run, RunFormat};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../suspension/tests/data")
        .join(name)
}

fn quiet() -> NetworkOptions {
    NetworkOptions {
        transient: 0.0,
        progress: false,
        ..Default::default()
    }
}

#[test]
fn a_2d_lfdem_folder_is_detected_and_analysed_under_both_conventions() {
    let dir = data("2d-N500-phi0.78-sigma50-2frames");
    assert_eq!(detect(&dir).unwrap(), RunFormat::Lfdem);
    let run = load_run(&dir).unwrap();
    let facts = run.facts();
    assert_eq!((facts.dim, facts.particles, facts.frames), (2, 500, 2));
    assert!(
        (facts.phi - 0.78).abs() < 0.005,
        "φ_A from radii and box: {}",
        facts.phi
    );
    assert_eq!(facts.stress, 50.0);
    assert!(run.rheology.is_some(), "data_* read");

    let out = tempfile::tempdir().unwrap();
    let avg = run_network(&dir, out.path(), &quiet()).unwrap();
    let csv = std::fs::read_to_string(out.path().join(files::PERSISTENCE)).unwrap();
    let rows: Vec<Vec<String>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), 4);
    // Frame 1 (strain 0.1) is thickened: many frictional contacts, some across the boundary.
    let open = &rows[2];
    let per = &rows[3];
    assert_eq!(
        (open[0].as_str(), open[2].as_str(), per[2].as_str()),
        ("1", "open", "periodic")
    );
    let (open_edges, per_edges): (usize, usize) =
        (open[3].parse().unwrap(), per[3].parse().unwrap());
    let (frictional, crossing): (usize, usize) = (per[8].parse().unwrap(), per[9].parse().unwrap());
    assert!(frictional > 100, "{frictional}");
    assert!(crossing > 0);
    assert_eq!(per_edges, frictional);
    assert_eq!(open_edges + crossing, frictional);
    // Cutting edges cannot lower τ0 (components only split) in this frame's data, and the
    // periodic quotient has winding loops.
    let tau1_open: f64 = open[5].parse().unwrap();
    let tau1_per: f64 = per[5].parse().unwrap();
    assert!(tau1_per >= tau1_open);
    let winding: usize = per[14].parse().unwrap();
    assert!(
        winding > 0,
        "a thickened periodic network has loops that wind"
    );
    assert_eq!(open[14], "0");
    assert!(avg.rheology.unwrap().eta_r.is_some());
    let meta = std::fs::read_to_string(out.path().join(files::METADATA)).unwrap();
    assert!(meta.contains("\"format\": \"lfdem\""));
}

#[test]
fn a_3d_lfdem_folder_gives_3d_shifts_and_a_lubrication_only_frame_gives_an_empty_network() {
    let out = tempfile::tempdir().unwrap();
    let dir = data("3d-N500-phi0.56-sigma10-2frames");
    let avg = run_network(&dir, out.path(), &quiet()).unwrap();
    let f = avg.facts.clone().unwrap();
    assert_eq!((f.dim, f.particles), (3, 500));
    assert!((f.phi - 0.56).abs() < 0.005, "{}", f.phi);
    let tau1 = avg.get(
        graph_persistence::Boundary::Periodic,
        study::network::Measure::Tau1,
    );
    assert_eq!(tau1.n, 2);

    let out2 = tempfile::tempdir().unwrap();
    let avg = run_network(&data("2d-N100-phi0.78-sigma10"), out2.path(), &quiet()).unwrap();
    assert_eq!(
        avg.get(
            graph_persistence::Boundary::Open,
            study::network::Measure::Edges
        )
        .mean,
        Some(0.0)
    );
    assert_eq!(
        avg.get(
            graph_persistence::Boundary::Periodic,
            study::network::Measure::Tau0
        )
        .mean,
        Some(0.0)
    );
}
