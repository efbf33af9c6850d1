//! How the binary reports a bad input: one line naming the file, the causes one per line with
//! `--verbose`, never a backtrace.

use std::process::Command;

fn study_fails(args: &[&str]) -> String {
    let r = Command::new(env!("CARGO_BIN_EXE_study"))
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    assert!(!r.status.success(), "{args:?} must fail");
    String::from_utf8_lossy(&r.stderr).into_owned()
}

#[test]
fn a_bad_frame_file_is_named_on_one_line_and_its_causes_listed_with_verbose() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(run.join("frames.jsonl"), "{\"strain\": oops}\n").unwrap();
    let run = run.display().to_string();
    let file = format!("{run}/frames.jsonl");

    let err = study_fails(&["network", &run]);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.starts_with("study: "), "{err}");
    assert!(err.contains(&file) && err.contains("line 1"), "{err}");
    assert!(!err.contains("backtrace"), "{err}");

    let err = study_fails(&["--verbose", "network", &run]);
    let lines: Vec<&str> = err.trim_end().lines().collect();
    assert_eq!(lines[0], format!("study: network of {run}"), "{err}");
    assert!(lines.len() >= 2, "the causes follow: {err}");
    assert!(
        lines[1..].iter().all(|l| l.starts_with("  caused by: ")),
        "{err}"
    );
    assert!(
        lines[1].contains(&file) && lines[1].contains("line 1"),
        "{err}"
    );
    assert!(!err.contains("backtrace"), "{err}");
}
