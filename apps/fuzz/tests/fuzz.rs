//! The harness under `cargo test`: a short fixed-seed fuzz of every target, which must find
//! nothing, and proof that the harness does catch what it looks for (a panic, an allocation
//! over the bound, a request refused at the hard cap), so that the first test can fail.

use fuzz_parsers::alloc::CountingAlloc;
use fuzz_parsers::{targets, Budget, Problem, Runner, Settings, Target, TargetReport};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Duration;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

/// Allocation counts are process-wide: one measuring test at a time.
static SERIAL: Mutex<()> = Mutex::new(());

fn findings_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fuzz-parsers-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn settings(iterations: u64, findings: &Path) -> Settings {
    Settings {
        seed: 20_240_601,
        budget: Budget::Iterations(iterations),
        findings: findings.to_path_buf(),
        timeout: Duration::from_secs(60),
        minimize: false,
        verbose: false,
    }
}

fn run(t: &Target, s: &Settings) -> TargetReport {
    Runner::new(t, s).expect("findings directory").run()
}

fn describe(r: &TargetReport) -> String {
    let mut s = format!(
        "{}: {} inputs, {} ok, {} err, {} findings",
        r.name, r.inputs, r.ok, r.err, r.finding_inputs
    );
    for f in &r.findings {
        s.push_str(&format!(
            "\n  {} × (first at iteration {}): {} {:?}",
            f.count, f.iteration, f.problem, f.files
        ));
    }
    s
}

#[test]
fn every_seed_parses() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    assert!(fuzz_parsers::alloc::installed());
    let dir = findings_dir("seeds");
    let s = settings(0, &dir);
    for t in targets::all() {
        let seeds = (t.seeds)();
        assert!(!seeds.is_empty(), "{} has no seed", t.name);
        let runner = Runner::new(&t, &s).unwrap();
        for (k, seed) in seeds.iter().enumerate() {
            let e = runner.execute(seed);
            assert!(
                matches!(e.result, Ok(Ok(()))),
                "seed {k} of {} does not parse: {:?}",
                t.name,
                e.result
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A few seconds in all: 1000 inputs per target (the resume target runs a simulation step per
/// input, so it gets fewer).
#[test]
fn a_short_fuzz_of_every_target_finds_nothing() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = findings_dir("short");
    let mut failed = Vec::new();
    for t in targets::all() {
        let n = if t.name == "resume" { 200 } else { 1000 };
        let r = run(&t, &settings(n, &dir));
        assert_eq!(r.inputs, n);
        assert!(r.ok > 0, "no input of {} parsed: {}", t.name, describe(&r));
        assert!(
            r.err > 0,
            "no input of {} was refused: {}",
            t.name,
            describe(&r)
        );
        if r.finding_inputs > 0 {
            failed.push(describe(&r));
        }
    }
    assert!(failed.is_empty(), "findings:\n{}", failed.join("\n"));
    let _ = std::fs::remove_dir_all(&dir);
}

fn self_test(name: &str) -> Target {
    targets::self_tests()
        .into_iter()
        .find(|t| t.name == name)
        .expect("a self-test target")
}

#[test]
fn the_harness_catches_a_panic_an_over_allocation_and_a_refused_request() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = findings_dir("self");

    let r = run(&self_test("selftest-panic"), &settings(50, &dir));
    assert!(
        r.finding_inputs > 0 && r.finding_inputs < 50,
        "{}",
        describe(&r)
    );
    assert_eq!(
        r.findings.len(),
        1,
        "one place, one finding: {}",
        describe(&r)
    );
    let f = &r.findings[0];
    match &f.problem {
        Problem::Panic { location, message } => {
            assert!(location.contains("targets.rs"), "{location}");
            assert!(message.starts_with("odd length"), "{message}");
        }
        other => panic!("{other}"),
    }
    // The input was saved, and it does panic.
    let saved = std::fs::read(&f.files[0]).unwrap();
    assert_eq!(saved.len() % 2, 1);

    let r = run(&self_test("selftest-alloc"), &settings(50, &dir));
    assert!(r.finding_inputs > 0, "{}", describe(&r));
    match r.findings[0].problem {
        Problem::Allocation { peak, bound } => {
            assert!(peak >= 100 << 20 && bound == 64 << 20, "{peak} {bound}")
        }
        ref other => panic!("{other}"),
    }

    let r = run(&self_test("selftest-refused"), &settings(3, &dir));
    assert_eq!(r.finding_inputs, 3, "{}", describe(&r));
    assert_eq!(r.findings[0].problem, Problem::Refused { size: 3 << 30 });
    let _ = std::fs::remove_dir_all(&dir);
}

/// The hard cap cannot be survived in-process (the refused `Vec::with_capacity` aborts):
/// the binary must say which target, and leave the input behind.
#[test]
fn the_hard_cap_aborts_naming_the_target_and_the_saved_input() {
    let dir = findings_dir("cap");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fuzz-parsers"))
        .args([
            "--target",
            "selftest-hard-cap",
            "--iterations",
            "1",
            "--findings",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    let inflight = dir.join("inflight-selftest-hard-cap.bin");
    assert!(
        err.contains("FINDING (hard cap): refused a request of 3221225472 bytes")
            && err.contains("target `selftest-hard-cap`")
            && err.contains(&inflight.display().to_string()),
        "{err}"
    );
    assert_eq!(std::fs::read(&inflight).unwrap(), b"x");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn findings_make_the_binary_fail_and_are_listed() {
    let dir = findings_dir("exit");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fuzz-parsers"))
        .args([
            "--target",
            "selftest-panic",
            "--iterations",
            "20",
            "--findings",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("selftest-panic") && text.contains("panic at"),
        "{text}"
    );
    let min = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".min.bin"))
        .count();
    assert_eq!(min, 1, "the first input of the finding, shrunk");
    let _ = std::fs::remove_dir_all(&dir);
}
