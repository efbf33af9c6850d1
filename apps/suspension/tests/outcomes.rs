//! How a run ends: finished, jammed (the flow stopped before the end strain under stress
//! control) or stopped by a guard (resumable); what `run.toml`'s directory then says, what
//! the binary exits with, and what is refused before anything is written.

mod common;

use common::{frames, tmp};
use std::fs;
use std::path::Path;
use std::process::{Command, Output};
use suspension::output::{CHECKPOINT_FILE, RHEOLOGY_FILE, RUN_TOML};
use suspension::{Config, RunOptions, RunOutcome, RunStatus};

/// A 2D scene above frictional jamming (φ_A 0.82 > φ_J^μ ≈ 0.795) at high stress: with seed 1
/// it jams at strain ≈ 0.044, within the first block of 1000 steps (under a second). The
/// guard keeps a regression from stepping forever: it would end `stopped`, not `jammed`.
fn jamming() -> Config {
    Config {
        dim: 2,
        particles: 40,
        phi: 0.82,
        stress: Some(50.0),
        strain: 1.0,
        transient: 0.0,
        seed: 1,
        fidelity: suspension::Fidelity::Drag,
        max_steps: Some(20_000),
        ..Config::default()
    }
}

/// A flowing scene (φ_A 0.78, σ̃ 10) over a short strain, several chunks.
fn flowing() -> Config {
    Config {
        dim: 2,
        particles: 40,
        phi: 0.78,
        stress: Some(10.0),
        strain: 0.12,
        frame_every: 0.01,
        frames_per_chunk: 3,
        transient: 0.05,
        seed: 11,
        fidelity: suspension::Fidelity::Drag,
        ..Config::default()
    }
}

fn rows(dir: &Path) -> Vec<u8> {
    fs::read(dir.join(RHEOLOGY_FILE)).unwrap()
}

#[test]
fn a_shear_jammed_run_ends_jammed_and_a_resume_does_not_restart_it() {
    let d = tmp("jammed");
    let s = suspension::run(&jamming(), &d, false).unwrap();
    assert_eq!(s.outcome, RunOutcome::Jammed, "{s:?}");
    assert!(!s.finished);
    assert!(s.strain > 0.0 && s.strain < 0.5, "jammed at {}", s.strain);
    assert_eq!(s.viscosity, f64::INFINITY);
    assert_eq!(s.mean_shear_rate, 0.0);
    assert_eq!(s.steps % 1000, 0, "judged on whole blocks: {}", s.steps);
    // The frames up to the jam are kept, one per rheology row.
    assert_eq!(frames(&d).len(), s.frames);
    assert!(s.frames >= 2);
    match suspension::run_status(&d).unwrap() {
        RunStatus::Jammed { strain } => assert_eq!(strain, s.strain),
        other => panic!("expected jammed, got {other:?}"),
    }
    assert!(suspension::is_over(&d) && !suspension::is_finished(&d));
    // Resuming leaves it alone: no step is taken, the same summary comes back.
    let before = (rows(&d), fs::read(d.join(CHECKPOINT_FILE)).unwrap());
    let again = suspension::resume(&d, false).unwrap();
    assert_eq!(again.outcome, RunOutcome::Jammed);
    assert_eq!((again.steps, again.strain), (s.steps, s.strain));
    assert_eq!(
        before,
        (rows(&d), fs::read(d.join(CHECKPOINT_FILE)).unwrap())
    );
    fs::remove_dir_all(&d).unwrap();
}

/// Found by the extremes table: at `full` fidelity, with its Cholesky solve, a jamming state's
/// step grew without bound (the displacement bound of a state that barely moves), and with
/// it the implicit springs' dashpots, until the factorisation failed on a non-positive pivot
/// before the jamming test's block of 1000 steps closed. The step over which the springs are
/// implicit is now capped at 10⁶ relaxation times, and the run ends `jammed`. The relaxation
/// time is the spring's against the drag alone: measured with the implicit dashpots included
/// it is the step itself, and the cap grew with the step (the two-stage default failed here
/// at 10¹³ time units).
#[test]
fn a_jamming_run_at_full_fidelity_ends_jammed_not_in_a_failed_factorisation() {
    for integrator in [
        suspension::Integrator::Midpoint,
        suspension::Integrator::Euler,
    ] {
        let d = tmp(&format!("jammed-full-{integrator:?}"));
        let c = Config {
            fidelity: suspension::Fidelity::Full,
            stress: Some(100.0),
            integrator,
            disp_max: Some(3e-3),
            ..jamming()
        };
        let s = suspension::run(&c, &d, false).unwrap();
        assert_eq!(s.outcome, RunOutcome::Jammed, "{integrator:?}: {s:?}");
        assert!(s.strain > 0.0 && s.strain < 0.5, "jammed at {}", s.strain);
        fs::remove_dir_all(&d).unwrap();
    }
}

#[test]
fn without_the_jamming_test_the_same_scene_only_stops_at_a_guard() {
    // What ends the run above is the test, not the scene: with it off the run steps on at
    // the same strain until a guard ends it.
    let d = tmp("nojam");
    let c = Config {
        jam_steps: 0,
        max_steps: Some(4000),
        ..jamming()
    };
    let s = suspension::run(&c, &d, false).unwrap();
    assert_eq!(s.outcome, RunOutcome::Stopped);
    assert_eq!(s.steps, 4000);
    assert!(s.strain < 0.5, "{}", s.strain);
    assert!(matches!(
        suspension::run_status(&d).unwrap(),
        RunStatus::Stopped { .. }
    ));
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn the_guards_stop_with_a_checkpoint_and_a_resume_continues_to_the_same_end() {
    let full = tmp("guard-full");
    let whole = suspension::run(&flowing(), &full, false).unwrap();
    assert_eq!(whole.outcome, RunOutcome::Finished);
    let steps = whole.steps;
    // Stopped by the plan's max_steps mid-chunk, then by a resume's own max_steps, then
    // resumed to the end: the frames and rows are those of the uninterrupted run.
    let d = tmp("guard-steps");
    let c = Config {
        max_steps: Some(steps / 3),
        ..flowing()
    };
    let s = suspension::run(&c, &d, false).unwrap();
    assert_eq!((s.outcome, s.steps), (RunOutcome::Stopped, steps / 3));
    assert!(!fs::read_to_string(d.join(RUN_TOML))
        .unwrap()
        .contains("max_steps"));
    match suspension::run_status(&d).unwrap() {
        RunStatus::Stopped { strain, frames } => {
            assert_eq!(strain, s.strain);
            assert_eq!(frames as usize, s.frames);
        }
        other => panic!("expected stopped, got {other:?}"),
    }
    let slice = RunOptions {
        max_steps: Some(steps / 3),
        ..Default::default()
    };
    let s = suspension::resume_with(&d, &slice).unwrap();
    assert_eq!((s.outcome, s.steps), (RunOutcome::Stopped, 2 * (steps / 3)));
    let s = suspension::resume(&d, false).unwrap();
    assert_eq!((s.outcome, s.steps), (RunOutcome::Finished, steps));
    assert_eq!(rows(&full), rows(&d));
    assert_eq!(frames(&full), frames(&d));
    assert_eq!(s.viscosity, whole.viscosity);
    assert_eq!(suspension::run_status(&d).unwrap(), RunStatus::Finished);
    // The wall-time guard: a tiny budget stops after the first step.
    let w = tmp("guard-wall");
    let c = Config {
        max_wall: Some(1e-9),
        ..flowing()
    };
    let s = suspension::run(&c, &w, false).unwrap();
    assert_eq!((s.outcome, s.steps), (RunOutcome::Stopped, 1));
    let s = suspension::resume(&w, false).unwrap();
    assert_eq!(s.outcome, RunOutcome::Finished);
    assert_eq!(rows(&full), rows(&w));
    for dir in [full, d, w] {
        fs::remove_dir_all(dir).unwrap();
    }
}

/// Found by fuzzing (apps/fuzz): a checkpoint whose checksum is right but whose box is not
/// the run's (here 10^299 times too wide) overflowed the cell grid of the first step. Values
/// no run can be in are refused by the decoder, a box that does not give back run.toml's φ by
/// `resume`, before anything is changed.
#[test]
fn a_checkpoint_that_is_not_this_runs_state_is_refused_before_a_step() {
    use suspension::output::Checkpoint;
    use suspension::space::Dim2;
    let d = tmp("foreign-checkpoint");
    let c = Config {
        max_steps: Some(30),
        ..flowing()
    };
    suspension::run(&c, &d, false).unwrap();
    let rows_before = rows(&d);
    let good = Checkpoint::<Dim2>::load(&d).unwrap().unwrap();
    let mut wide = good.clone();
    wide.box_lengths[0] *= 1e299;
    wide.save(&d).unwrap();
    let e = suspension::resume(&d, false).unwrap_err().to_string();
    assert!(
        e.contains("checkpoint.bin") && e.contains("run.toml says φ = 0.78"),
        "{e}"
    );
    assert_eq!(rows(&d), rows_before, "nothing was truncated");
    let mut nan = good.clone();
    nan.strain = f64::NAN;
    nan.save(&d).unwrap();
    let e = suspension::resume(&d, false).unwrap_err().to_string();
    assert!(e.contains("strain is NaN"), "{e}");
    good.save(&d).unwrap();
    assert_eq!(
        suspension::resume(&d, false).unwrap().outcome,
        RunOutcome::Finished
    );
    let _ = fs::remove_dir_all(&d);
}

#[test]
fn no_frames_past_the_transient_average_to_nan_not_to_the_transient() {
    let d = tmp("transient");
    let c = Config {
        strain: 0.05,
        transient: 1.0,
        ..flowing()
    };
    let s = suspension::run(&c, &d, false).unwrap();
    assert_eq!(s.outcome, RunOutcome::Finished);
    assert_eq!((s.frames, s.averaged_frames), (6, 0));
    assert!(s.viscosity.is_nan() && s.mean_shear_rate.is_nan(), "{s:?}");
    assert!(s.contacts_per_particle.is_nan());
    fs::remove_dir_all(&d).unwrap();
}

/// The folder `d` holds nothing (or does not exist).
fn empty(d: &Path) -> bool {
    fs::read_dir(d).map_or(true, |mut e| e.next().is_none())
}

#[test]
fn a_refused_run_writes_nothing_and_a_good_rerun_works() {
    let d = tmp("refused");
    // Too few particles for the box: found while building the simulation.
    let tiny = Config {
        particles: 2,
        ..flowing()
    };
    let e = suspension::run(&tiny, &d, false).unwrap_err();
    assert!(e.to_string().contains("particles"), "{e}");
    assert!(empty(&d), "a refused run left {d:?} behind");
    // Far more particles than any machine's memory: refused before allocating.
    let huge = Config {
        particles: 100_000_000_000,
        ..flowing()
    };
    let e = suspension::run(&huge, &d, false).unwrap_err();
    assert!(
        e.to_string().contains("particles") && e.to_string().contains("bytes"),
        "{e}"
    );
    assert!(empty(&d));
    let s = suspension::run(&flowing(), &d, false).unwrap();
    assert_eq!(s.outcome, RunOutcome::Finished);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn memory_is_checked_against_what_the_machine_has() {
    let c = Config {
        stress: Some(1.0),
        particles: 10_000,
        ..Config::default()
    };
    assert!(c.check_memory(1e12).is_ok());
    let e = c.check_memory(1e6).unwrap_err().to_string();
    assert!(e.contains("10000 particles need at least"), "{e}");
    let c = Config {
        particles: u32::MAX as usize + 1,
        ..c
    };
    let e = c.check_memory(f64::INFINITY).unwrap_err().to_string();
    assert!(e.contains("32 bits"), "{e}");
}

fn suspension(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_suspension"))
        .args(args)
        .output()
        .expect("the suspension binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn the_exit_status_says_how_the_run_ended() {
    let d = tmp("cli-jam");
    let out = d.display().to_string();
    let scene = [
        "run",
        "--quiet",
        "--dim",
        "2",
        "--particles",
        "40",
        "--phi",
        "0.82",
        "--stress",
        "50",
        "--strain",
        "1",
        "--transient",
        "0",
        "--seed",
        "1",
        "--fidelity",
        "drag",
        "--max-steps",
        "20000",
        "--out",
    ];
    let jam = suspension(&[&scene[..], &[out.as_str()]].concat());
    assert_eq!(jam.status.code(), Some(3), "{}", text(&jam.stderr));
    assert!(
        text(&jam.stdout).starts_with("jammed"),
        "{}",
        text(&jam.stdout)
    );
    assert!(text(&jam.stdout).contains("eta_r = inf"));
    // A resume of a jammed run re-reads it and says so again.
    let again = suspension(&["resume", "--quiet", &out]);
    assert_eq!(again.status.code(), Some(3), "{}", text(&again.stderr));
    fs::remove_dir_all(&d).unwrap();

    let flow = [
        "run",
        "--quiet",
        "--particles",
        "40",
        "--phi",
        "0.78",
        "--stress",
        "10",
        "--strain",
        "0.15",
        "--transient",
        "0.02",
        "--fidelity",
        "drag",
        "--out",
    ];
    let d = tmp("cli-stop");
    let out = d.display().to_string();
    let stop = suspension(&[&flow[..], &[out.as_str(), "--max-steps", "50"]].concat());
    assert_eq!(stop.status.code(), Some(4), "{}", text(&stop.stderr));
    assert!(text(&stop.stdout).starts_with("stopped"));
    let slice = suspension(&["resume", "--quiet", "--max-steps", "50", &out]);
    assert_eq!(slice.status.code(), Some(4), "{}", text(&slice.stderr));
    let done = suspension(&["resume", "--quiet", &out]);
    assert_eq!(done.status.code(), Some(0), "{}", text(&done.stderr));
    assert!(text(&done.stdout).starts_with("finished"));
    // The summary names the step that ran, which the default chooses by stress (σ̃ = 10 in
    // 2D: 6·10⁻³), also on resume.
    let step = format!(
        "midpoint at disp_max {:e}",
        suspension::config::lfdem_accuracy_step(2, 10.0)
    );
    for s in [&stop, &done] {
        assert!(text(&s.stdout).contains(&step), "{}", text(&s.stdout));
    }
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn the_binary_refuses_bad_plans_in_one_line_before_writing_anything() {
    let d = tmp("cli-refused");
    let out = d.display().to_string();
    let base = [
        "run",
        "--quiet",
        "--phi",
        "0.78",
        "--stress",
        "10",
        "--fidelity",
        "drag",
        "--out",
    ];
    // A scene naming the midpoint step, then a tolerance below its measured error.
    let scene = format!("{}.toml", d.display());
    fs::write(&scene, "integrator = \"midpoint\"\n").unwrap();
    let short = ["--particles", "40", "--strain", "0.05", "--transient", "0"];
    for (extra, says) in [
        (
            &[&short[..], &["--config", &scene, "--tolerance", "0.0005"]].concat()[..],
            "beyond what the midpoint step's error is measured to meet",
        ),
        (
            &[&short[..], &["--integrator", "heun", "--tolerance", "0.01"]].concat()[..],
            "the integrator named is heun",
        ),
        // The default transient (1) is beyond the end strain: nothing would be averaged.
        (&["--particles", "40", "--strain", "0.05"][..], "transient"),
        (
            &["--particles", "2", "--strain", "0.05", "--transient", "0"][..],
            "box side",
        ),
        (
            &[
                "--particles",
                "100000000000",
                "--strain",
                "0.05",
                "--transient",
                "0",
            ][..],
            "bytes",
        ),
    ] {
        let r = suspension(&[&base[..], &[out.as_str()], extra].concat());
        let err = text(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{extra:?}: {err}");
        assert!(err.contains(says), "{extra:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
        assert!(empty(&d), "{extra:?} left {d:?} behind");
    }
    let r = suspension(&[&base[..], &[out.as_str()], &short[..]].concat());
    assert_eq!(r.status.code(), Some(0), "{}", text(&r.stderr));
    fs::remove_dir_all(&d).unwrap();
    fs::remove_file(&scene).unwrap();
}

#[test]
fn a_closed_stdout_does_not_end_or_fail_a_run() {
    let d = tmp("cli-pipe");
    let mut child = Command::new(env!("CARGO_BIN_EXE_suspension"))
        .args([
            "run",
            "--quiet",
            "--particles",
            "20",
            "--phi",
            "0.7",
            "--stress",
            "1",
            "--strain",
            "0.05",
            "--transient",
            "0",
            "--fidelity",
            "drag",
            "--out",
        ])
        .arg(&d)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The reader goes away before the summary is printed (as `… | head -0` would).
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = text(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        d.join("rheology.csv").is_file(),
        "the run's files are there"
    );
}
