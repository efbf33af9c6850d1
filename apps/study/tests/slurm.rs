//! The Slurm engine through the `study` binary, against a real Slurm.
//!
//! The tests that need a running cluster use whatever `sbatch`/`sinfo` reach (`SLURM_CONF` from
//! `.ci/slurm/start.sh DIR` and `. DIR/env`, as `.ci/run` does). Where no cluster answers they
//! print why and return early, unless `REQUIRE_SLURM=1` (set by `.ci/run`): then they fail, so
//! that a broken Slurm cannot pass CI silently. The checks of the "no Slurm" message need no
//! cluster and always run.
//!
//! Each sweep is tiny (2D, N = 40, strain 0.1, the `drag` simulator): a task takes a second or
//! two, so the time goes to Slurm's scheduling and `sbatch --wait`'s polling.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant, SystemTime};
use study::sweep::{PointStatus, Sweep};

const STUDY: &str = env!("CARGO_BIN_EXE_study");

/// The tiny sweep's settings (the state grid is added per test). The fidelity is named: the
/// cheapest model keeps each task at a second or two whatever the default becomes.
const TINY: [&str; 12] = [
    "--fidelity",
    "drag",
    "--dim",
    "2",
    "--particles",
    "40",
    "--strain",
    "0.1",
    "--frame-every",
    "0.05",
    "--transient",
    "0",
];

/// `study ARGS` without backtraces (the messages are checked as a user sees them; the
/// variables would also reach the Slurm tasks through sbatch's environment).
fn study(args: &[&str]) -> Command {
    let mut c = Command::new(STUDY);
    c.args(args)
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE")
        .stdin(Stdio::null());
    c
}

struct Ran {
    ok: bool,
    stdout: String,
    stderr: String,
}

fn run(mut c: Command) -> Ran {
    let Output {
        status,
        stdout,
        stderr,
    } = c.output().expect("the study binary runs");
    Ran {
        ok: status.success(),
        stdout: String::from_utf8_lossy(&stdout).into_owned(),
        stderr: String::from_utf8_lossy(&stderr).into_owned(),
    }
}

/// `study sweep` of the tiny settings over `phi` × `stress` into `out`, on Slurm, waiting.
fn sweep_on_slurm(out: &Path, phi: &str, stress: &str, seed: &str) -> Ran {
    let out = out.to_str().unwrap();
    let mut args = vec!["sweep", "--phi", phi, "--stress", stress, "--seed", seed];
    args.extend(TINY);
    args.extend(["--out", out, "--engine", "slurm", "--wait"]);
    run(study(&args))
}

/// Run `program args` with a time limit; `Err` says why it did not answer.
fn answer(program: &str, args: &[&str], limit: Duration) -> Result<String, String> {
    let mut child = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("`{program}` cannot run ({e})"))?;
    let t0 = Instant::now();
    while child.try_wait().map_err(|e| e.to_string())?.is_none() {
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("`{program}` gave no answer within {limit:?}"));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    if out.status.success() {
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    } else {
        Err(format!(
            "`{program} {}` failed: {}",
            args.join(" "),
            // The last line is the one that says what went wrong (sinfo's `fatal: ...`).
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .rfind(|l| !l.trim().is_empty())
                .unwrap_or("")
                .trim()
        ))
    }
}

/// Why these tests cannot use `what` here: `Ok(())` to go on, `Err` to return early (after
/// saying why); panics instead under `REQUIRE_SLURM=1`.
fn need(test: &str, what: &str, check: Result<(), String>) -> Result<(), ()> {
    let Err(why) = check else { return Ok(()) };
    if std::env::var("REQUIRE_SLURM").is_ok_and(|v| v == "1") {
        panic!("{test}: REQUIRE_SLURM=1 but {what} is not usable here: {why}");
    }
    eprintln!(
        "{test}: skipped, {what} is not usable here: {why} (start a one-node cluster with \
         `.ci/slurm/start.sh DIR` and `. DIR/env`; REQUIRE_SLURM=1 turns this skip into a failure)"
    );
    Err(())
}

/// A running cluster: `sinfo` answers and shows a node that can take jobs.
fn cluster() -> Result<(), String> {
    let states = answer("sinfo", &["-h", "-N", "-o", "%t"], Duration::from_secs(30))?;
    let usable = |s: &str| ["idle", "mix", "alloc"].contains(&s.trim_end_matches(['*', '~']));
    if states.lines().any(usable) {
        Ok(())
    } else {
        Err(format!(
            "sinfo shows no node that takes jobs ({:?})",
            states.trim()
        ))
    }
}

/// Every file under `dir` with its modification time.
fn mtimes(dir: &Path) -> BTreeMap<PathBuf, SystemTime> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let m = e.metadata().unwrap();
            if m.is_dir() {
                stack.push(e.path());
            } else {
                out.insert(e.path(), m.modified().unwrap());
            }
        }
    }
    out
}

/// The Slurm task logs of a point folder.
fn logs(point_dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(point_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            n.starts_with("slurm-") && n.ends_with(".log")
        })
        .collect();
    v.sort();
    v
}

/// The submission folders `DIR/slurm/submit-NNN`.
fn submissions(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("slurm"))
        .map(|rd| rd.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    v.retain(|p| {
        p.file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("submit-")
    });
    v.sort();
    v
}

fn assert_point_outputs(sweep: &Sweep, k: usize) {
    let p = &sweep.manifest.points[k];
    let d = sweep.point_dir(p);
    assert_eq!(
        sweep.status(p),
        PointStatus::Done,
        "point {k} in {}",
        d.display()
    );
    for f in [
        "point.json",
        "sim.done",
        "sim/run.toml",
        "sim/rheology.csv",
        "network/persistence.csv",
        "network/averages.json",
    ] {
        assert!(d.join(f).is_file(), "{f} missing in {}", d.display());
    }
    let csv = std::fs::read_to_string(d.join("network/persistence.csv")).unwrap();
    assert!(csv.starts_with("frame,strain,boundary,edges,tau0,tau1"));
    // Frames at strain 0, 0.05 and 0.1, each under both conventions.
    assert!(csv.lines().count() > 4, "{csv}");
    for marker in ["slurm.queued", "slurm.running", "failed"] {
        assert!(!d.join(marker).exists(), "{marker} left in {}", d.display());
    }
    let logs = logs(&d);
    assert_eq!(logs.len(), 1, "one task log in {}: {logs:?}", d.display());
    let log = std::fs::read_to_string(&logs[0]).unwrap();
    assert!(log.contains(&format!("study run-point {k} ")), "{log}");
    assert!(log.contains("== exit 0 "), "{log}");
}

#[test]
fn a_tiny_sweep_runs_as_one_job_array_and_is_not_resubmitted() {
    let name = "a_tiny_sweep_runs_as_one_job_array_and_is_not_resubmitted";
    if need(name, "a Slurm cluster", cluster()).is_err() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let t0 = Instant::now();
    let r = sweep_on_slurm(&out, "0.68,0.7", "1,10", "1");
    eprintln!(
        "{name}: 4 points through Slurm in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    assert!(r.ok, "the sweep failed:\n{}\n{}", r.stdout, r.stderr);
    // stdout is the job id alone (for scripts); stderr tells what happened.
    let job = r.stdout.trim();
    assert!(
        !job.is_empty() && job.chars().all(|c| c.is_ascii_digit()),
        "{:?}",
        r.stdout
    );
    assert!(
        r.stderr
            .contains(&format!("submitted Slurm job {job}: 4 task(s)")),
        "{}",
        r.stderr
    );
    assert!(r.stderr.contains("4 of 4 tasks done"), "{}", r.stderr);

    let sweep = Sweep::open(&out).unwrap();
    assert_eq!(sweep.manifest.points.len(), 4);
    for k in 0..4 {
        assert_point_outputs(&sweep, k);
    }
    let subs = submissions(&out);
    assert_eq!(subs.len(), 1, "{subs:?}");
    assert_eq!(
        std::fs::read_to_string(subs[0].join("job_id"))
            .unwrap()
            .trim(),
        job
    );
    assert_eq!(
        std::fs::read_to_string(subs[0].join("tasks.tsv"))
            .unwrap()
            .lines()
            .count(),
        4
    );
    // 4 points × 2 conventions.
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 1 + 8, "{summary}");

    let st = run(study(&["status", out.to_str().unwrap()]));
    assert!(st.ok, "{}", st.stderr);
    let lines: Vec<&str> = st.stdout.lines().collect();
    assert_eq!(lines.len(), 5, "{}", st.stdout);
    assert!(
        lines[..4].iter().all(|l| l.ends_with(" done")),
        "{}",
        st.stdout
    );
    assert_eq!(lines[4], "4 points: 4 done");

    // The same command again: nothing left to submit, nothing touched.
    let before = mtimes(&out.join("points"));
    let again = sweep_on_slurm(&out, "0.68,0.7", "1,10", "1");
    assert!(again.ok, "{}", again.stderr);
    assert_eq!(again.stdout.trim(), "", "no job id: nothing was submitted");
    assert!(
        again
            .stderr
            .contains("nothing to submit (4 of 4 points done"),
        "{}",
        again.stderr
    );
    assert_eq!(submissions(&out).len(), 1);
    assert_eq!(mtimes(&out.join("points")), before);

    // The report reads the points as it would after a local sweep.
    let rep = run(study(&["report", out.to_str().unwrap()]));
    assert!(rep.ok, "{}", rep.stderr);
    let md = std::fs::read_to_string(out.join("report/report.md")).unwrap();
    assert!(md.contains("fig4_total_persistence.png"), "{md}");
    assert!(out.join("report/fig4_total_persistence.png").is_file());
}

#[test]
fn a_failed_task_is_reported_with_its_log_and_only_it_is_redone() {
    let name = "a_failed_task_is_reported_with_its_log_and_only_it_is_redone";
    if need(name, "a Slurm cluster", cluster()).is_err() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let outs = out.to_str().unwrap();
    let t0 = Instant::now();

    // A dry run writes the manifest (and the script) without submitting: the points' folders
    // are known before anything runs.
    let mut args = vec!["sweep", "--phi", "0.7", "--stress", "1,10", "--seed", "5"];
    args.extend(TINY);
    args.extend(["--out", outs, "--engine", "slurm", "--dry-run"]);
    let dry = run(study(&args));
    assert!(dry.ok, "{}", dry.stderr);
    assert!(
        dry.stdout.contains("#SBATCH --array=0-1\n"),
        "{}",
        dry.stdout
    );
    assert!(submissions(&out).is_empty(), "a dry run submits nothing");
    let sweep = Sweep::open(&out).unwrap();
    let (good, bad) = (&sweep.manifest.points[0], &sweep.manifest.points[1]);
    let (good_dir, bad_dir) = (sweep.point_dir(good), sweep.point_dir(bad));

    // Sabotage point 1: a plain file where its simulation folder goes makes its task fail
    // (root, who runs these tests, ignores permissions, so a read-only folder would not).
    std::fs::create_dir_all(&bad_dir).unwrap();
    std::fs::write(bad_dir.join("sim"), "not a folder\n").unwrap();

    let r = sweep_on_slurm(&out, "0.7", "1,10", "5");
    assert!(
        !r.ok,
        "one task failed, so the sweep must fail:\n{}",
        r.stderr
    );
    assert!(r.stderr.contains("1 of 2 tasks of job"), "{}", r.stderr);
    assert!(r.stderr.contains("rerun the same command"), "{}", r.stderr);
    assert_point_outputs(&sweep, 0);
    assert!(matches!(sweep.status(bad), PointStatus::Failed(_)));
    let bad_logs = logs(&bad_dir);
    assert_eq!(bad_logs.len(), 1, "{bad_logs:?}");
    let log_text = std::fs::read_to_string(&bad_logs[0]).unwrap();
    assert!(log_text.contains("File exists"), "{log_text}");
    assert!(log_text.contains("== exit 1 "), "{log_text}");
    assert!(
        r.stderr.contains(&bad_logs[0].display().to_string()),
        "{}",
        r.stderr
    );

    // `study status` names the failure and its log.
    let st = run(study(&["status", outs]));
    assert!(st.ok, "{}", st.stderr);
    let line = st
        .stdout
        .lines()
        .find(|l| l.contains(&bad.dir_name()))
        .unwrap_or_else(|| panic!("no line for point 1 in\n{}", st.stdout));
    assert!(line.contains("failed: "), "{line}");
    assert!(line.contains("File exists"), "{line}");
    assert!(
        line.ends_with(&format!("(log: {})", bad_logs[0].display())),
        "{line}"
    );
    assert!(
        st.stdout.contains("2 points: 1 done, 1 failed"),
        "{}",
        st.stdout
    );

    // Remove the cause and rerun the same command: only point 1 is submitted, point 0's files
    // are left exactly as they were.
    std::fs::remove_file(bad_dir.join("sim")).unwrap();
    let before = mtimes(&good_dir);
    let again = sweep_on_slurm(&out, "0.7", "1,10", "5");
    assert!(again.ok, "{}\n{}", again.stdout, again.stderr);
    assert!(
        again.stderr.contains("1 task(s) for 1 of 2 points"),
        "{}",
        again.stderr
    );
    let subs = submissions(&out);
    assert_eq!(subs.len(), 2, "{subs:?}");
    assert_eq!(
        std::fs::read_to_string(subs[1].join("tasks.tsv")).unwrap(),
        format!("1\t{}\n", bad.dir_name())
    );
    assert_eq!(mtimes(&good_dir), before, "the finished point was touched");
    let sweep = Sweep::open(&out).unwrap();
    assert_eq!(sweep.status(good), PointStatus::Done);
    assert_eq!(sweep.status(bad), PointStatus::Done);
    // The failed attempt's log stays beside the new one.
    assert_eq!(logs(&bad_dir).len(), 2);
    let st = run(study(&["status", outs]));
    assert!(st.stdout.contains("2 points: 2 done"), "{}", st.stdout);
    eprintln!(
        "{name}: dry run, failed array, status, resubmission in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}

/// The one line a user without Slurm gets: what is wrong, and `--engine local`.
fn assert_no_slurm_line(r: &Ran, cause: &str) {
    assert!(!r.ok, "the sweep must fail without Slurm");
    let err = r.stderr.trim();
    assert_eq!(err.lines().count(), 1, "one line, got:\n{err}");
    assert!(err.contains("no Slurm here"), "{err}");
    assert!(err.contains(cause), "{err}");
    assert!(err.contains("--engine local"), "{err}");
}

#[test]
fn without_sbatch_one_line_suggests_the_local_engine() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let empty = tmp.path().join("bin");
    std::fs::create_dir_all(&empty).unwrap();
    let mut args = vec!["sweep", "--phi", "0.7", "--stress", "1"];
    args.extend(TINY);
    args.extend(["--out", out.to_str().unwrap(), "--engine", "slurm"]);
    let mut c = study(&args);
    c.env("PATH", &empty);
    let r = run(c);
    assert_no_slurm_line(&r, "`sbatch` is not on PATH");
    assert!(!out.exists(), "nothing is written without Slurm");

    // The same for the full campaign.
    let full = tmp.path().join("full");
    let mut c = study(&["full", "--engine", "slurm", "--out", full.to_str().unwrap()]);
    c.env("PATH", &empty);
    assert_no_slurm_line(&run(c), "`sbatch` is not on PATH");
    assert!(!full.exists());
}

#[test]
fn a_controller_that_does_not_answer_gets_the_same_line() {
    let name = "a_controller_that_does_not_answer_gets_the_same_line";
    let installed = std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default())
        .any(|d| d.join("sbatch").is_file())
        .then_some(())
        .ok_or_else(|| "`sbatch` is not on PATH".to_string());
    if need(name, "sbatch", installed).is_err() {
        return;
    }
    // A configuration whose controller port nobody listens on.
    let port = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap().port()
    };
    let tmp = tempfile::tempdir().unwrap();
    let conf = tmp.path().join("slurm.conf");
    std::fs::write(
        &conf,
        format!(
            "ClusterName=nobody\nSlurmctldHost=localhost(127.0.0.1)\nSlurmctldPort={port}\n\
             NodeName=localhost CPUs=1 State=UNKNOWN\nPartitionName=p Nodes=localhost Default=YES\n"
        ),
    )
    .unwrap();
    let out = tmp.path().join("sweep");
    let mut args = vec!["sweep", "--phi", "0.7", "--stress", "1"];
    args.extend(TINY);
    args.extend(["--out", out.to_str().unwrap(), "--engine", "slurm"]);
    let mut c = study(&args);
    c.env("SLURM_CONF", &conf);
    let t0 = Instant::now();
    let r = run(c);
    eprintln!("{name}: answered in {:.1} s", t0.elapsed().as_secs_f64());
    assert_no_slurm_line(&r, "the Slurm controller is not answering");
    assert!(!out.exists(), "nothing is written without Slurm");
}

#[test]
fn the_full_campaign_dry_run_writes_one_array_per_sweep() {
    // No Slurm needed: a dry run only writes the manifests and the batch scripts.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("full");
    let outs = out.to_str().unwrap();
    let r = run(study(&[
        "full",
        "--engine",
        "slurm",
        "--dry-run",
        "--out",
        outs,
        "--partition",
        "long",
        "--time",
        "2-00:00:00",
        "--cpus-per-task",
        "2",
        "--mem",
        "2G",
        "--array-limit",
        "40",
        "--sbatch-arg=--account=abc",
    ]));
    assert!(r.ok, "{}", r.stderr);
    let presets = study::presets::full();
    let total: usize = presets.iter().map(|p| p.states.len()).sum();
    for preset in &presets {
        let (sweep, points) = (preset.name, preset.states.len());
        let dir = out.join(sweep);
        let script = std::fs::read_to_string(dir.join("slurm/dry-run/job.sh")).unwrap();
        for want in [
            format!("#SBATCH --array=0-{}%40\n", points - 1),
            "#SBATCH --partition=long\n".into(),
            "#SBATCH --time=2-00:00:00\n".into(),
            "#SBATCH --cpus-per-task=2\n".into(),
            "#SBATCH --mem=2G\n".into(),
            format!("#SBATCH --job-name=study-{sweep}\n"),
        ] {
            assert!(
                script.contains(&want),
                "{want:?} missing in {sweep}:\n{script}"
            );
        }
        assert!(r.stdout.contains(&script), "the script is printed");
        let tasks = std::fs::read_to_string(dir.join("slurm/dry-run/tasks.tsv")).unwrap();
        assert_eq!(tasks.lines().count(), points);
        assert!(submissions(&dir).is_empty(), "nothing submitted");
        assert!(r.stderr.contains("'--account=abc'"), "{}", r.stderr);
    }
    let st = run(study(&["status", outs]));
    assert!(st.ok, "{}", st.stderr);
    assert!(
        st.stdout.trim_end().ends_with(&format!(
            "{total} points: {total} pending (in {} sweeps)",
            presets.len()
        )),
        "{}",
        st.stdout
    );
}

#[test]
fn full_runs_only_the_named_sweeps_and_refuses_an_unknown_one_before_writing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("full");
    let outs = out.to_str().unwrap();
    let dry = |sweeps: &str| {
        run(study(&[
            "full",
            "--engine",
            "slurm",
            "--dry-run",
            "--out",
            outs,
            "--sweeps",
            sweeps,
        ]))
    };
    let r = dry("size-3d,sweep-3d2");
    assert!(!r.ok, "an unknown sweep is refused");
    assert!(
        r.stderr.contains("sweep-3d2") && r.stderr.contains("size-2d"),
        "names the bad one and the ones there are: {}",
        r.stderr
    );
    assert!(!out.exists(), "nothing is written before the refusal");
    let r = dry("size-3d");
    assert!(r.ok, "{}", r.stderr);
    let made: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "report")
        .collect();
    assert_eq!(made, vec!["size-3d".to_string()]);
}

#[test]
fn a_cancelled_task_leaves_failed_with_its_log_and_is_resumed() {
    let name = "a_cancelled_task_leaves_failed_with_its_log_and_is_resumed";
    if need(name, "a Slurm cluster", cluster()).is_err() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let outs = out.to_str().unwrap();
    let t0 = Instant::now();
    // One point long enough (strain 30: a few seconds) to be caught running; no --wait, so
    // the command returns with the job id.
    let args = [
        "sweep",
        "--phi",
        "0.7",
        "--stress",
        "1",
        "--particles",
        "40",
        "--strain",
        "30",
        "--frame-every",
        "0.5",
        "--fidelity",
        "drag",
        "--transient",
        "0",
        "--out",
        outs,
        "--engine",
        "slurm",
    ];
    let r = run(study(&args));
    assert!(r.ok, "{}", r.stderr);
    let job = r.stdout.trim().to_string();
    assert!(
        job.chars().all(|c| c.is_ascii_digit()) && !job.is_empty(),
        "{job:?}"
    );
    let sweep = Sweep::open(&out).unwrap();
    let p = &sweep.manifest.points[0];
    let dir = sweep.point_dir(p);

    // Submitting again while the task is queued or running submits nothing.
    let twice = run(study(&args));
    assert!(twice.ok, "{}", twice.stderr);
    assert_eq!(twice.stdout.trim(), "", "no second job");
    assert!(
        twice.stderr.contains(&format!(
            "point 0 is already queued or running as Slurm task {job}_0: left alone"
        )),
        "{}",
        twice.stderr
    );
    assert!(
        twice.stderr.contains("nothing to submit"),
        "{}",
        twice.stderr
    );
    assert_eq!(submissions(&out).len(), 1);

    // Wait until the task runs and its simulation has started, then cancel the job.
    let deadline = Instant::now() + Duration::from_secs(120);
    while !(dir.join("slurm.running").is_file() && dir.join("sim/run.toml").is_file()) {
        assert!(
            Instant::now() < deadline,
            "the task did not start within 120 s"
        );
        assert!(
            !dir.join("done").exists(),
            "finished before it could be cancelled"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let st = run(study(&["status", outs]));
    assert!(
        st.stdout
            .contains(&format!("running (Slurm task {job}_0 on ")),
        "{}",
        st.stdout
    );
    answer("scancel", &[&job], Duration::from_secs(30)).unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while !dir.join("failed").is_file() {
        assert!(Instant::now() < deadline, "no `failed` 60 s after scancel");
        std::thread::sleep(Duration::from_millis(100));
    }
    let log = logs(&dir);
    assert_eq!(log.len(), 1, "{log:?}");
    // The batch script writes its last line after `failed`: wait for it.
    let deadline = Instant::now() + Duration::from_secs(30);
    while !std::fs::read_to_string(&log[0])
        .unwrap()
        .contains("== exit 143 ")
    {
        assert!(
            Instant::now() < deadline,
            "no exit line in {}",
            log[0].display()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let st = run(study(&["status", outs]));
    let line = st.stdout.lines().next().unwrap_or("");
    assert!(
        line.contains(&format!(
            "failed: Slurm task {job}_0 ended without finishing the point (killed by a signal"
        )),
        "{line}"
    );
    assert!(
        line.ends_with(&format!("(log: {})", log[0].display())),
        "{line}"
    );
    assert!(!dir.join("slurm.running").exists());
    let strain_at_cancel = suspension::folder::RunFolder::new(dir.join("sim")).latest_strain();
    assert!(strain_at_cancel < 30.0, "{strain_at_cancel}");

    // The same command with --wait resumes the cancelled run (Slurm may still be tidying the
    // cancelled job up: it is not live any more, so the point is submitted again).
    let mut again = args.to_vec();
    again.push("--wait");
    let r = run(study(&again));
    assert!(r.ok, "{}\n{}", r.stdout, r.stderr);
    assert_eq!(sweep.status(p), PointStatus::Done);
    let logs = logs(&dir);
    assert_eq!(logs.len(), 2, "{logs:?}");
    let second = logs.iter().find(|l| **l != log[0]).unwrap();
    let text = std::fs::read_to_string(second).unwrap();
    assert!(text.contains("point 0: Resumed"), "{text}");
    eprintln!(
        "{name}: cancelled at strain {strain_at_cancel:.2}, resumed, done in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}

#[test]
fn a_marker_left_by_a_task_killed_hard_shows_as_stale_and_is_resubmitted() {
    let name = "a_marker_left_by_a_task_killed_hard_shows_as_stale_and_is_resubmitted";
    if need(name, "a Slurm cluster", cluster()).is_err() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let outs = out.to_str().unwrap();
    let mut args = vec!["sweep", "--phi", "0.7", "--stress", "2", "--seed", "9"];
    args.extend(TINY);
    args.extend(["--out", outs, "--engine", "slurm", "--dry-run"]);
    assert!(run(study(&args)).ok);
    let sweep = Sweep::open(&out).unwrap();
    let p = &sweep.manifest.points[0];
    let dir = sweep.point_dir(p);
    // What a task killed with SIGKILL (or lost with its node) leaves: its `running` marker,
    // naming a task Slurm no longer knows.
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("slurm-999999_0.log");
    std::fs::write(&log, "== study run-point 0: killed\n").unwrap();
    std::fs::write(
        dir.join("slurm.running"),
        format!(
            "999999_0 node9 2026-01-01T00:00:00+00:00 {}\n",
            log.display()
        ),
    )
    .unwrap();
    let st = run(study(&["status", outs]));
    assert!(st.ok, "{}", st.stderr);
    let line = st.stdout.lines().next().unwrap_or("");
    assert!(
        line.contains("stale: Slurm task 999999_0 was running and is no longer in the queue"),
        "{line}"
    );
    assert!(
        line.ends_with(&format!("(log: {})", log.display())),
        "{line}"
    );
    assert!(st.stdout.contains("1 points: 1 stale"), "{}", st.stdout);

    // The sweep again: the stale point is submitted and finished.
    let r = sweep_on_slurm(&out, "0.7", "2", "9");
    assert!(r.ok, "{}\n{}", r.stdout, r.stderr);
    assert!(
        r.stderr.contains("1 task(s) for 1 of 1 points"),
        "{}",
        r.stderr
    );
    assert_eq!(sweep.status(p), PointStatus::Done);
    assert!(!dir.join("slurm.running").exists());
    let st = run(study(&["status", outs]));
    assert!(st.stdout.contains("1 points: 1 done"), "{}", st.stdout);
}
