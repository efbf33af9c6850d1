//! `suspension validate` as a library call: points run in parallel come back in plan order,
//! the reports list every point in grid order, a second call re-summarises the finished
//! points without running them again, and a record of an earlier session carries its
//! finished points to a new folder.

use std::fs;
use suspension::run::{run_status, run_with, RunOptions, RunStatus};
use suspension::validate::{
    point_dir, read_record, report_finished, validate, Origin, Plan, Point, Scene,
};
use suspension::Fidelity;

fn tiny_plan() -> Plan {
    let points = [0.5, 5.0, 1.0]
        .into_iter()
        .map(|stress| Point {
            dim: 2,
            particles: 30,
            phi: 0.7,
            stress,
            scene: Scene::default(),
        })
        .collect();
    Plan {
        quick: true,
        extremes: false,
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
    let (results, checks) = validate(&plan, &out, "test", 2, &[], false, &mut |r| {
        seen.push(r.point)
    })
    .unwrap();
    assert_eq!(seen.len(), 3);
    let order: Vec<Point> = results.iter().map(|r| r.point).collect();
    assert_eq!(
        order, plan.points,
        "results follow the plan, not the finishing order"
    );
    assert!(results.iter().all(|r| r.measured.strain >= plan.strain));
    assert!(!checks.is_empty());
    let csv = fs::read_to_string(out.join("validate.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3, "{csv}");
    // The table is in grid order (by σ̃ here), not in the plan's 0.5, 5, 1.
    for (line, stress) in csv.lines().skip(1).zip(["0.5", "1", "5"]) {
        assert_eq!(line.split(',').nth(3), Some(stress), "{line}");
    }
    assert!(out.join("validate.md").exists() && out.join("flow_curve.png").exists());
    let svg = fs::read_to_string(out.join("flow_curve.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("relative viscosity"));

    // A finished point is not run again: no step is taken, no wall time added.
    assert!(point_dir(&out, &plan.points[1])
        .join(suspension::output::RUN_TOML)
        .exists());
    let (again, _) = validate(&plan, &out, "test", 1, &[], false, &mut |_| {}).unwrap();
    for (a, b) in results.iter().zip(&again) {
        assert_eq!(a.measured.viscosity, b.measured.viscosity);
        assert_eq!(a.measured.steps, b.measured.steps);
        assert_eq!(
            a.measured.wall_seconds, b.measured.wall_seconds,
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
                scene: Scene::default(),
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
    let e = report_finished(&plan, &out, "test", &[]).unwrap_err();
    assert!(e.to_string().contains("no state points"), "{e}");
    validate(&ran, &out, "test", 2, &[], false, &mut |_| {}).unwrap();
    let (results, checks) = report_finished(&plan, &out, "test", &[]).unwrap();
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
fn the_full_plan_runs_2d_whole_then_3d_lowest_stress_first_and_covers_the_grid_once() {
    let plan = Plan::full();
    assert_eq!(plan.points.len(), 60);
    let split = plan.points.iter().position(|p| p.dim == 3).unwrap();
    assert_eq!(split, 30, "the 30 points of 2D come first");
    for grid in [&plan.points[..split], &plan.points[split..]] {
        assert!(grid.iter().all(|p| p.dim == grid[0].dim));
        // Stress never falls along the run order; within a stress, fraction rises.
        assert!(grid
            .windows(2)
            .all(|w| w[0].stress < w[1].stress
                || (w[0].stress == w[1].stress && w[0].phi < w[1].phi)));
        // Six fractions at the lowest stress (four flow curves and two nearer jamming),
        // the four flow curves at each of the six others.
        let lowest = grid.iter().filter(|p| p.stress == 0.1).count();
        assert_eq!(lowest, 6);
        let curves: Vec<f64> = grid[lowest..lowest + 4].iter().map(|p| p.phi).collect();
        assert!(grid[lowest..]
            .chunks(4)
            .all(|c| c.iter().map(|p| p.phi).eq(curves.iter().copied())));
        assert!(grid[..4].iter().map(|p| p.phi).eq(curves.iter().copied()));
        let top = curves.iter().copied().fold(0.0, f64::max);
        assert!(grid[4..6].iter().all(|p| p.phi > top));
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

#[test]
fn a_point_a_killed_grid_had_started_finishes_before_new_ones_start() {
    let out = std::env::temp_dir().join(format!("suspension-started-{}", std::process::id()));
    let _ = fs::remove_dir_all(&out);
    let plan = tiny_plan();
    let last = plan.points[2];
    let stopped = run_with(
        &plan.config(&last),
        &point_dir(&out, &last),
        &RunOptions {
            progress: false,
            stop_after_steps: Some(5),
            ..Default::default()
        },
    );
    assert!(!stopped.unwrap().finished);
    assert!(matches!(
        run_status(&point_dir(&out, &last)).unwrap(),
        RunStatus::InProgress { .. }
    ));
    let mut order = Vec::new();
    let (results, _) = validate(&plan, &out, "test", 1, &[], false, &mut |r| {
        order.push(r.point)
    })
    .unwrap();
    assert_eq!(order, [last, plan.points[0], plan.points[1]]);
    assert_eq!(results.len(), 3);
    fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_record_carries_finished_points_to_a_new_folder_and_only_the_rest_run() {
    let base = std::env::temp_dir().join(format!("suspension-record-{}", std::process::id()));
    let _ = fs::remove_dir_all(&base);
    let (first, second) = (base.join("first"), base.join("second"));
    let plan = tiny_plan();
    let (ran, _) = validate(&plan, &first, "test", 2, &[], false, &mut |_| {}).unwrap();
    // The record of the first folder, less its σ̃ = 5 row, in a folder with no runs.
    let csv = fs::read_to_string(first.join("validate.csv")).unwrap();
    let kept: Vec<&str> = csv
        .lines()
        .filter(|l| l.split(',').nth(3) != Some("5"))
        .collect();
    assert_eq!(kept.len(), 1 + 2);
    let path = base.join("record.csv");
    fs::write(&path, kept.join("\n") + "\n").unwrap();
    let record = read_record(&plan, &path).unwrap();
    assert_eq!(record.len(), 2);
    for r in &record {
        let run = ran.iter().find(|x| x.point == r.point).unwrap();
        assert_eq!(
            r.measured.viscosity, run.measured.viscosity,
            "exact round trip"
        );
        assert_eq!(r.measured.shear_rate, run.measured.shear_rate);
        assert_eq!(r.measured.steps, run.measured.steps);
        assert!(matches!(r.origin, Origin::Record { .. }));
    }
    let mut ran_here = Vec::new();
    let (results, _) = validate(&plan, &second, "test", 2, &record, false, &mut |r| {
        ran_here.push(r.point)
    })
    .unwrap();
    assert_eq!(
        ran_here,
        [plan.points[1]],
        "only the point missing from the record runs"
    );
    assert!(!point_dir(&second, &plan.points[0]).exists());
    assert_eq!(results.len(), 3);
    for (a, b) in results.iter().zip(&ran) {
        assert_eq!(a.measured.viscosity, b.measured.viscosity, "{:?}", a.point);
    }
    let md = fs::read_to_string(second.join("validate.md")).unwrap();
    assert!(
        md.contains("2 of these 3 points come from the record"),
        "{md}"
    );
    // The new folder's CSV is a whole record again: the grid carries on from it.
    let again = read_record(&plan, &second.join("validate.csv")).unwrap();
    assert_eq!(again.len(), 3);
    // A report from the record alone needs no runs folder.
    let (reported, _) = report_finished(&plan, &base.join("third"), "test", &record).unwrap();
    assert_eq!(reported.len(), 2);
    fs::remove_dir_all(&base).unwrap();
}

#[test]
fn a_record_not_of_this_plan_is_refused_with_its_line_and_a_jammed_point_is_kept() {
    let base = std::env::temp_dir().join(format!("suspension-badrecord-{}", std::process::id()));
    fs::create_dir_all(&base).unwrap();
    let plan = tiny_plan();
    let header = "dim,particles,phi,stress,viscosity,shear_rate,frictional_fraction,\
contacts_per_particle,mean_overlap,max_overlap,steps,strain,wall_seconds,seconds_per_strain";
    let row = |stress: &str, strain: &str| {
        format!("2,30,0.7,{stress},10,0.05,0.1,1.5,0.01,0.05,100,{strain},1.000,20.000")
    };
    let cases = [
        (
            format!("{}\n", header.replace("viscosity", "eta")),
            1,
            "header",
        ),
        (format!("{header}\n{}\n", row("0.5", "0.05")), 0, ""),
        (
            format!("{header}\n{}\n{}\n", row("0.5", "0.05"), row("2", "0.05")),
            3,
            "not a point of this plan",
        ),
        (
            format!("{header}\n{}\n{}\n", row("1", "0.05"), row("1", "0.05")),
            3,
            "twice",
        ),
        (
            format!("{header}\n{}\n", row("5", "0.04")),
            2,
            "strain 0.04",
        ),
        (
            format!("{header}\n{}\n", row("5", "0.05").replace(",10,", ",ten,")),
            2,
            "`viscosity`: `ten`",
        ),
        (
            format!("{header}\n{}\n", row("5", "0.05") + ",7"),
            2,
            "15 fields",
        ),
        // A jammed point, as `validate.csv` writes it: carried on, not refused.
        (
            format!(
                "{header}\n{}\n",
                row("5", "0.05").replace(",10,0.05,", ",inf,0,")
            ),
            0,
            "",
        ),
        (
            format!("{header}\n{}\n", row("5", "0.05").replace(",0.7,", ",inf,")),
            2,
            "`phi`: `inf` is not a finite number",
        ),
        (
            format!(
                "{header}\n{}\n",
                row("5", "0.05").replace(",0.05,1.000,", ",NaN,1.000,")
            ),
            2,
            "`strain`: `NaN` is not a finite number",
        ),
    ];
    for (k, (text, line, says)) in cases.iter().enumerate() {
        let path = base.join(format!("case{k}.csv"));
        fs::write(&path, text).unwrap();
        match read_record(&plan, &path) {
            Ok(r) => assert_eq!((*line, r.len()), (0, 1), "case {k} should fail"),
            Err(e) => {
                let msg = e.to_string();
                assert!(*line > 0, "case {k}: {msg}");
                assert!(msg.contains(&format!("line {line}:")), "case {k}: {msg}");
                assert!(msg.contains(says), "case {k}: {msg}");
            }
        }
    }
    let jammed = read_record(&plan, &base.join("case7.csv")).unwrap();
    assert!(jammed[0].measured.viscosity.is_infinite());
    assert_eq!(jammed[0].measured.shear_rate, 0.0);
    fs::remove_dir_all(&base).unwrap();
}

#[test]
fn a_point_that_jams_is_reported_as_jammed_and_carried_in_the_record() {
    let base = std::env::temp_dir().join(format!("suspension-jamgrid-{}", std::process::id()));
    let _ = fs::remove_dir_all(&base);
    // φ_A 0.82 at σ̃ = 50 (above frictional jamming) jams within a few hundredths of strain;
    // 0.7 at σ̃ = 1 flows.
    let point = |phi: f64, stress: f64| Point {
        dim: 2,
        particles: 40,
        phi,
        stress,
        scene: Scene::default(),
    };
    let (jam, flow) = (point(0.82, 50.0), point(0.7, 1.0));
    let plan = Plan {
        points: vec![jam, flow],
        strain: 0.2,
        transient: 0.0,
        ..tiny_plan()
    };
    let out = base.join("grid");
    let (results, checks) = validate(&plan, &out, "test", 1, &[], false, &mut |_| {}).unwrap();
    let m = &results[0].measured;
    assert!(m.jammed, "{m:?}");
    assert_eq!((m.viscosity, m.shear_rate), (f64::INFINITY, 0.0));
    assert!(m.strain > 0.0 && m.strain < plan.strain, "{}", m.strain);
    assert!(!results[1].measured.jammed && results[1].measured.viscosity.is_finite());
    assert!(matches!(
        run_status(&point_dir(&out, &jam)).unwrap(),
        RunStatus::Jammed { .. }
    ));
    let flagged = checks
        .iter()
        .find(|c| c.name.contains("φ = 0.82, σ̃ = 50"))
        .expect("the jammed point is a check of its own");
    assert!(
        flagged.measured.starts_with("jammed at strain"),
        "{flagged:?}"
    );
    let csv = fs::read_to_string(out.join("validate.csv")).unwrap();
    let line = csv.lines().find(|l| l.contains(",0.82,")).unwrap();
    assert!(
        line.contains(",inf,0,") && line.ends_with(",jammed"),
        "{line}"
    );
    let md = fs::read_to_string(out.join("validate.md")).unwrap();
    assert!(md.contains("| jammed at strain"), "{md}");
    // A rerun re-reads the jammed point, steps nothing; the report lists it too.
    let (again, _) = validate(&plan, &out, "test", 1, &[], false, &mut |_| {}).unwrap();
    assert_eq!(again[0].measured, *m);
    let (reported, _) = report_finished(&plan, &out, "test", &[]).unwrap();
    assert_eq!(reported.len(), 2);
    // Its record carries the jammed point as it is.
    let record = read_record(&plan, &out.join("validate.csv")).unwrap();
    let kept = record.iter().find(|r| r.point == jam).unwrap();
    assert!(kept.measured.jammed && kept.measured.strain == m.strain);
    // A jammed row must say inf and lie within the plan's strain; outcomes are named.
    for (from, to, says) in [
        (",inf,0,", ",12,0,", "jammed point with viscosity `12`"),
        (",jammed", ",stuck", "`stuck` is neither"),
    ] {
        let bad = csv.replace(line, &line.replace(from, to));
        let path = base.join("bad.csv");
        fs::write(&path, bad).unwrap();
        let e = read_record(&plan, &path).unwrap_err().to_string();
        assert!(e.contains(says), "{e}");
    }
    let shorter = Plan {
        strain: m.strain / 2.0,
        ..plan.clone()
    };
    let path = base.join("jammed-only.csv");
    fs::write(&path, format!("{}\n{line}\n", csv.lines().next().unwrap())).unwrap();
    assert_eq!(read_record(&plan, &path).unwrap().len(), 1);
    let e = read_record(&shorter, &path).unwrap_err().to_string();
    assert!(e.contains("beyond the plan's"), "{e}");
    fs::remove_dir_all(&base).unwrap();
}
