//! `suspension validate` as a library call: points run in parallel come back in plan order,
//! the reports list every point in grid order, and a second call re-summarises the finished
//! points without running them again.

use std::fs;
use suspension::validate::{point_dir, validate, Plan, Point};
use suspension::Fidelity;

fn tiny_plan() -> Plan {
    let points = [0.5, 5.0, 1.0]
        .into_iter()
        .map(|stress| Point {
            dim: 2,
            particles: 30,
            phi: 0.7,
            stress,
        })
        .collect();
    Plan {
        quick: true,
        points,
        strain: 0.05,
        transient: 0.01,
        fidelity: Fidelity::Drag,
    }
}

#[test]
fn parallel_points_land_in_plan_order_and_a_rerun_only_resummarises() {
    let out = std::env::temp_dir().join(format!("suspension-validate-{}", std::process::id()));
    let _ = fs::remove_dir_all(&out);
    let plan = tiny_plan();
    let mut seen = Vec::new();
    let (results, checks) = validate(&plan, &out, "test", 2, &mut |r| seen.push(r.point)).unwrap();
    assert_eq!(seen.len(), 3);
    let order: Vec<Point> = results.iter().map(|r| r.point).collect();
    assert_eq!(
        order, plan.points,
        "results follow the plan, not the finishing order"
    );
    assert!(results.iter().all(|r| r.summary.finished));
    assert!(!checks.is_empty());
    let csv = fs::read_to_string(out.join("validate.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3, "{csv}");
    // The table is in grid order (by σ̃ here), not in the plan's 0.5, 5, 1.
    for (line, stress) in csv.lines().skip(1).zip(["0.5", "1", "5"]) {
        assert_eq!(line.split(',').nth(3), Some(stress), "{line}");
    }
    assert!(out.join("validate.md").exists() && out.join("flow_curve.png").exists());

    // A finished point is not run again: no step is taken, no wall time added.
    assert!(point_dir(&out, &plan.points[1])
        .join(suspension::output::RUN_TOML)
        .exists());
    let (again, _) = validate(&plan, &out, "test", 1, &mut |_| {}).unwrap();
    for (a, b) in results.iter().zip(&again) {
        assert_eq!(a.summary.viscosity, b.summary.viscosity);
        assert_eq!(a.summary.steps, b.summary.steps);
        assert_eq!(
            a.summary.wall_seconds, b.summary.wall_seconds,
            "{:?}",
            a.point
        );
    }
    fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_partial_grid_reports_what_it_has_and_decides_nothing_on_a_cut_curve() {
    let out = std::env::temp_dir().join(format!("suspension-validate-part-{}", std::process::id()));
    let _ = fs::remove_dir_all(&out);
    let mut plan = tiny_plan();
    plan.quick = false;
    plan.points = [0.68, 0.7]
        .into_iter()
        .flat_map(|phi| {
            [0.5, 1.0, 2.0, 5.0].into_iter().map(move |stress| Point {
                dim: 2,
                particles: 30,
                phi,
                stress,
            })
        })
        .collect();
    // Everything but the last point (φ = 0.7 at σ̃ = 5) has run: φ = 0.7's curve has three
    // stresses, enough to be decided were it whole.
    let ran = Plan {
        points: plan.points[..7].to_vec(),
        ..plan.clone()
    };
    // Before anything has run there is nothing to report, and the error says so.
    let e = suspension::validate::report_finished(&plan, &out, "test").unwrap_err();
    assert!(e.to_string().contains("no state points"), "{e}");
    validate(&ran, &out, "test", 2, &mut |_| {}).unwrap();
    let (results, checks) = suspension::validate::report_finished(&plan, &out, "test").unwrap();
    assert_eq!(results.len(), 7, "the unrun point is not run by a report");
    assert!(!point_dir(&out, &plan.points[7]).exists());
    let cut = checks
        .iter()
        .find(|c| c.name.contains("φ = 0.7:") && c.name.contains("thickening"))
        .expect("the cut curve still reports its thickening");
    assert!(
        cut.name.contains("σ̃ = 2)"),
        "labelled by the stress it reached: {}",
        cut.name
    );
    assert_eq!(cut.pass, None, "a cut flow curve decides nothing");
    let whole = checks
        .iter()
        .find(|c| c.name.contains("φ = 0.68:") && c.name.contains("thickening"))
        .unwrap();
    assert!(
        whole.pass.is_some(),
        "the whole curve is decided: {whole:?}"
    );
    fs::remove_dir_all(&out).unwrap();
}

#[test]
fn the_full_plan_alternates_dimensions_and_covers_the_grid_once() {
    let plan = Plan::full();
    assert_eq!(plan.points.len(), 60);
    // 8 flow curves of 7 stresses, 2D and 3D in turn ...
    let (curves, jamming) = plan.points.split_at(56);
    let dims: Vec<usize> = curves.chunks(7).map(|c| c[0].dim).collect();
    assert_eq!(dims, [2, 3, 2, 3, 2, 3, 2, 3]);
    assert!(curves
        .chunks(7)
        .all(|c| c.iter().all(|p| p.dim == c[0].dim && p.phi == c[0].phi)));
    // ... then the lowest stress nearer jamming than any flow curve, two fractions each.
    for dim in [2, 3] {
        let top = curves
            .iter()
            .filter(|p| p.dim == dim)
            .map(|p| p.phi)
            .fold(0.0, f64::max);
        let near: Vec<_> = jamming.iter().filter(|p| p.dim == dim).collect();
        assert_eq!(near.len(), 2);
        assert!(near.iter().all(|p| p.phi > top && p.stress == 0.1));
    }
    let mut keys: Vec<String> = plan
        .points
        .iter()
        .map(|p| format!("{}-{}-{}", p.dim, p.phi, p.stress))
        .collect();
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), 60);
}
