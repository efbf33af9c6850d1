//! `suspension validate --extremes`: the scene list and its selection, a refused row is a row
//! with its message (the table goes on), and a second session, or a record of an earlier one,
//! runs no finished row again.

use std::fs;
use suspension::config::TOLERANCE_RANGE;
use suspension::validate::{point_dir, read_record, validate, Plan, Point, Scene};
use suspension::{Fidelity, KnRule};

#[test]
fn the_table_has_every_extreme_in_both_dimensions_and_selects_rows_by_name_or_id() {
    let plan = Plan::extremes();
    assert!(plan.extremes && plan.fidelity == Fidelity::Full);
    // Every row in 2D and in 3D, side by side, each id once.
    for pair in plan.points.chunks(2) {
        assert_eq!(pair[0].scene.name, pair[1].scene.name);
        assert_eq!((pair[0].dim, pair[1].dim), (2, 3));
    }
    let row = |name: &str, dim: usize| -> Point {
        *plan
            .points
            .iter()
            .find(|p| p.scene.name == name && p.dim == dim)
            .unwrap_or_else(|| panic!("no row {name} in {dim}D"))
    };
    for dim in [2, 3] {
        for stress in [0.01, 0.1, 100.0, 1000.0] {
            let p = row(&format!("stress-{stress}"), dim);
            assert_eq!(p.stress, stress);
        }
        // Beyond frictional jamming (0.795 in 2D, 0.58 in 3D).
        assert!(row("jammed", dim).phi > [0.795, 0.58][dim - 2]);
        assert_eq!(plan.config(&row("delta-1e-4", dim)).delta, 1e-4);
        let tol = plan.config(&row("tolerance-max", dim));
        assert_eq!(tol.tolerance, Some(TOLERANCE_RANGE.1));
        tol.validate().expect("the largest tolerance is accepted");
        assert!(tol.disp_max_value() > plan.config(&row("reference", dim)).disp_max_value());
        assert_eq!(plan.config(&row("kn-auto", dim)).kn_rule, KnRule::Auto);
        assert_eq!(row("n2", dim).particles, 2);
        let big = plan.config(&row("n8000", dim));
        assert_eq!(big.particles, 8000);
        assert!(big.strain <= 0.02, "a big system runs a tiny strain");
        // Every row's strain is small, and its averages are over its second half.
        for p in plan.points.iter().filter(|p| p.dim == dim) {
            let c = plan.config(p);
            assert!(c.strain <= 0.5 && c.strain > 0.0, "{p:?}");
            assert!((c.transient - c.strain / 2.0).abs() < 1e-12);
        }
    }
    let ids: Vec<String> = plan
        .points
        .iter()
        .map(suspension::extremes::row_id)
        .collect();
    let mut unique = ids.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), ids.len(), "{ids:?}");

    // A name takes both dimensions, an id one, in plan order whatever the list's order.
    let both = plan.select("stress-100").unwrap();
    assert_eq!(both.points.len(), 2);
    assert!(both.points.iter().all(|p| p.stress == 100.0));
    let some = plan.select(" n2-3d ,stress-0.01").unwrap();
    let got: Vec<String> = some
        .points
        .iter()
        .map(suspension::extremes::row_id)
        .collect();
    assert_eq!(got, ["stress-0.01-2d", "stress-0.01-3d", "n2-3d"]);
    assert!(some.extremes);
    let e = plan.select("stress-5").unwrap_err();
    assert!(e.contains("stress-5") && e.contains("stress-1000"), "{e}");
    assert!(plan.select(" , ").is_err());
}

/// An extremes plan of two fast rows: N = 2 (refused: its box is too small) and a tiny
/// flowing 2D scene at `drag`.
fn tiny_plan() -> Plan {
    let scene = |name| Scene {
        name,
        strain: Some(0.02),
        ..Scene::default()
    };
    Plan {
        points: vec![
            Point {
                dim: 2,
                particles: 2,
                phi: 0.7,
                stress: 1.0,
                scene: scene("n2"),
            },
            Point {
                dim: 2,
                particles: 30,
                phi: 0.7,
                stress: 1.0,
                scene: scene("tiny"),
            },
        ],
        fidelity: Fidelity::Drag,
        ..Plan::extremes()
    }
}

#[test]
fn a_refused_row_is_a_row_with_its_message_and_the_table_goes_on() {
    let out = std::env::temp_dir().join(format!("suspension-extremes-{}", std::process::id()));
    let _ = fs::remove_dir_all(&out);
    let plan = tiny_plan();
    let (results, checks) = validate(&plan, &out, "test", 1, &[], false, &mut |_| {}).unwrap();
    assert!(checks.is_empty());
    assert_eq!(results.len(), 2);
    let refused = &results[0].measured;
    assert_eq!(refused.outcome(), "refused");
    let message = &refused.refusal.as_ref().unwrap().message;
    assert!(message.contains("too small"), "{message}");
    assert!(
        !point_dir(&out, &plan.points[0]).exists(),
        "nothing written"
    );
    let ran = &results[1].measured;
    assert_eq!(ran.outcome(), "finished");
    assert!(
        ran.balance.is_some_and(|b| b.is_finite() && b >= 0.0),
        "{:?}",
        ran.balance
    );
    assert_eq!(results[0].measured.balance, None);
    assert!(ran.steps > 0 && (ran.strain - 0.02).abs() < 1e-12);

    let csv = fs::read_to_string(out.join("extremes.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    assert!(lines[1].starts_with("n2-2d,") && lines[1].contains(",refused,"));
    assert!(lines[1].contains("too small"), "{}", lines[1]);
    assert!(lines[2].starts_with("tiny-2d,") && lines[2].contains(",finished,"));
    let md = fs::read_to_string(out.join("extremes.md")).unwrap();
    assert!(md.contains("`n2-2d` (refused before starting)"), "{md}");
    assert!(md.contains("Produced by `test`"), "{md}");
    fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_second_session_or_a_record_runs_no_finished_row_again() {
    let base = std::env::temp_dir().join(format!("suspension-extremes-r-{}", std::process::id()));
    let _ = fs::remove_dir_all(&base);
    let plan = tiny_plan();
    let out = base.join("first");
    let (first, _) = validate(&plan, &out, "test", 1, &[], false, &mut |_| {}).unwrap();
    // Again into the same folder: the finished row is only re-summarised (no step taken, no
    // wall time added), the refused one refused again.
    let mut ran = Vec::new();
    let (again, _) = validate(&plan, &out, "test", 1, &[], false, &mut |r| {
        ran.push(r.measured.wall_seconds)
    })
    .unwrap();
    assert_eq!(ran.len(), 2);
    for (a, b) in first.iter().zip(&again) {
        assert_eq!(a.measured.steps, b.measured.steps);
        assert_eq!(a.measured.wall_seconds, b.measured.wall_seconds);
        assert_eq!(a.measured.outcome(), b.measured.outcome());
    }
    assert_eq!(first[1].measured.balance, again[1].measured.balance);

    // The record of that session carries both rows to a new folder, which runs nothing.
    let record = read_record(&plan, &out.join("extremes.csv")).unwrap();
    assert_eq!(record.len(), 2);
    assert_eq!(record[0].measured.outcome(), "refused");
    assert!(record[0]
        .measured
        .refusal
        .as_ref()
        .unwrap()
        .message
        .contains("too small"));
    assert_eq!(record[1].measured.steps, first[1].measured.steps);
    let fresh = base.join("second");
    let mut told = 0;
    let (carried, _) =
        validate(&plan, &fresh, "test", 1, &record, false, &mut |_| told += 1).unwrap();
    assert_eq!(told, 0, "nothing ran");
    assert!(!fresh.join("runs").exists());
    assert_eq!(carried.len(), 2);
    let csv = |dir: &std::path::Path| fs::read_to_string(dir.join("extremes.csv")).unwrap();
    assert_eq!(csv(&fresh), csv(&out), "the same table");

    // A finished row of another strain, or a row the plan does not have, is refused with
    // its line.
    let mut longer = plan.clone();
    longer.points[1].scene.strain = Some(0.03);
    let e = read_record(&longer, &out.join("extremes.csv")).unwrap_err();
    assert!(
        e.to_string().contains("line 3") && e.to_string().contains("ran to strain"),
        "{e}"
    );
    // A message with commas and quotes is quoted (RFC 4180) and reads back whole.
    let original = first[0].measured.refusal.as_ref().unwrap().message.clone();
    let tricky = "the box, at 3.453, is \"too small\"";
    let quoted = format!("\"{}\"", tricky.replace('"', "\"\""));
    fs::write(
        base.join("quoted.csv"),
        csv(&out).replace(&original, &quoted),
    )
    .unwrap();
    let back = read_record(&plan, &base.join("quoted.csv")).unwrap();
    assert_eq!(back[0].measured.refusal.as_ref().unwrap().message, tricky);
    let stray = csv(&out).replace("tiny-2d", "huge-2d");
    fs::write(base.join("stray.csv"), stray).unwrap();
    let e = read_record(&plan, &base.join("stray.csv")).unwrap_err();
    assert!(
        e.to_string().contains("line 3") && e.to_string().contains("huge-2d"),
        "{e}"
    );
    fs::remove_dir_all(&base).unwrap();
}
