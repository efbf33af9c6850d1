//! The `persistence` binary end to end: good files, every bad-input case, stdin.

use serde_json::{json, Value};
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_persistence"))
}

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("persistence-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn json_of(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

const EXAMPLE: &str = "source,target,weight\n0,1,5.0\n2,3,4.0\n1,2,2.0\n0,2,1.5\n";

#[test]
fn the_issue_example_exactly() {
    let path = write("example.csv", EXAMPLE);
    let v = json_of(&bin().arg("diagram").arg(&path).output().unwrap());
    let expected = json!({"order": "superlevel", "floor": 0.0, "vertices": 4, "edges": 4, "excluded_edges": 0,
        "diagrams": [
          {"dimension": 0, "pairs": [{"birth": 4.0, "death": 2.0}, {"birth": 5.0, "death": null}]},
          {"dimension": 1, "pairs": [{"birth": 1.5, "death": null}]}],
        "total_persistence": [7.0, 1.5]});
    for (key, want) in expected.as_object().unwrap() {
        assert_eq!(&v[key], want, "key {key}");
    }
    assert_eq!(v["boundary"], "open");
}

#[test]
fn stdin_and_output_file() {
    let mut child = bin()
        .args(["diagram", "-", "--betti-grid", "3"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(EXAMPLE.as_bytes())
        .unwrap();
    let v = json_of(&child.wait_with_output().unwrap());
    assert_eq!(v["betti_curve"]["thresholds"], json!([5.0, 2.5, 0.0]));
    assert_eq!(v["betti_curve"]["betti0"], json!([1, 2, 1]));
    assert_eq!(v["betti_curve"]["betti1"], json!([0, 0, 1]));

    let path = write("example2.csv", EXAMPLE);
    let out_path = path.with_extension("json");
    let out = bin()
        .arg("diagram")
        .arg(&path)
        .arg("--output")
        .arg(&out_path)
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&out_path).unwrap()).unwrap();
    assert_eq!(v["total_persistence"], json!([7.0, 1.5]));
}

#[test]
fn sublevel_has_a_ceiling_and_floor_reports_exclusions() {
    let path = write("sub.csv", EXAMPLE);
    let v = json_of(
        &bin()
            .args(["diagram", "--order", "sublevel"])
            .arg(&path)
            .output()
            .unwrap(),
    );
    assert_eq!(v["order"], "sublevel");
    assert!(v.get("floor").is_none());
    assert_eq!(v["ceiling"], Value::Null, "infinite ceiling");
    assert_eq!(v["end"], 5.0);
    let out = bin()
        .args(["diagram", "--floor", "1.8"])
        .arg(&path)
        .output()
        .unwrap();
    let v = json_of(&out);
    assert_eq!(v["excluded_edges"], 1);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("1 edge(s) below the floor 1.8"), "{err}");
}

#[test]
fn bad_inputs_fail_with_one_line_naming_file_and_line() {
    let cases = [
        (
            "missing.csv",
            "source,weight\n0,1\n",
            "missing column `target`",
        ),
        (
            "unparsable.csv",
            "source,target,weight\n0,1,abc\n",
            "line 2: unparsable weight `abc`",
        ),
        (
            "nan.csv",
            "source,target,weight\n0,1,1\n1,2,NaN\n",
            "line 3: weight `NaN` is not a finite number",
        ),
        (
            "inf.csv",
            "source,target,weight\n0,1,inf\n",
            "line 2: weight `inf` is not a finite number",
        ),
        (
            "selfloop.csv",
            "source,target,weight\n0,1,1\n\n2,2,1\n",
            "line 4: self-loop on vertex 2",
        ),
        (
            "negative.csv",
            "source,target,weight\n-1,1,1\n",
            "line 2: negative vertex id `-1`",
        ),
        (
            "fields.csv",
            "source,target,weight\n0,1\n",
            "line 2: expected 3 fields",
        ),
        ("empty.csv", "", "empty input"),
    ];
    for (name, text, message) in cases {
        let path = write(name, text);
        let out = bin().arg("diagram").arg(&path).output().unwrap();
        assert!(!out.status.success(), "{name} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{name}: one line, got {err}");
        assert!(err.contains(name), "{name}: names the file: {err}");
        assert!(
            err.contains(message),
            "{name}: expected `{message}` in {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    let out = bin()
        .args(["diagram", "/no/such/file.csv"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/file.csv"));
}

#[test]
fn shift_columns_default_to_periodic_with_windings_and_spanning() {
    let ring = "source,target,weight,shift_x,shift_y\n0,1,4,0,0\n1,2,3,0,0\n2,3,2,0,0\n3,0,1,1,0\n";
    let path = write("ring.csv", ring);
    let v = json_of(
        &bin()
            .args(["diagram", "--cycles"])
            .arg(&path)
            .output()
            .unwrap(),
    );
    assert_eq!(v["boundary"], "periodic");
    assert_eq!(v["diagrams"][1]["pairs"][0]["winding"], json!([1, 0]));
    assert_eq!(v["diagrams"][1]["pairs"][0]["cycle"], json!([3, 0, 1, 2]));
    assert_eq!(v["spanning"]["rank_thresholds"], json!([1.0, null]));
    assert_eq!(v["spanning"]["axis_thresholds"], json!([1.0, null]));
    let open = json_of(
        &bin()
            .args(["diagram", "--boundary", "open"])
            .arg(&path)
            .output()
            .unwrap(),
    );
    assert_eq!(open["diagrams"][1]["pairs"], json!([]));
    assert_eq!(open["cut_edges"], 1);
    let plain = write("plain.csv", EXAMPLE);
    let out = bin()
        .args(["diagram", "--boundary", "periodic"])
        .arg(&plain)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("needs shift columns"));
}

#[test]
fn triangles_report_dimension_two() {
    let k4 = "source,target,weight\n0,1,6\n0,2,5\n0,3,4\n1,2,3\n1,3,2\n2,3,1\n";
    let path = write("k4.csv", k4);
    let v = json_of(
        &bin()
            .args(["diagram", "--triangles"])
            .arg(&path)
            .output()
            .unwrap(),
    );
    assert_eq!(v["triangles"], 4);
    assert_eq!(
        v["diagrams"][2]["pairs"],
        json!([{"birth": 1.0, "death": null}])
    );
    assert_eq!(v["total_persistence"], json!([6.0, 0.0, 1.0]));
}

#[test]
fn distances_between_written_diagrams() {
    let a = write("da.csv", EXAMPLE);
    let b = write(
        "db.csv",
        "source,target,weight\n0,1,5.0\n2,3,3.0\n1,2,2.0\n",
    );
    let (ja, jb) = (a.with_extension("json"), b.with_extension("json"));
    for (csv, json) in [(&a, &ja), (&b, &jb)] {
        assert!(bin()
            .arg("diagram")
            .arg(csv)
            .arg("-o")
            .arg(json)
            .status()
            .unwrap()
            .success());
    }
    // Dimension 0: {(4,2), (5,∞→0)} vs {(3,2), (5,∞→0)}: the (4,2)–(3,2) match costs 1.
    let v = json_of(&bin().arg("distance").arg(&ja).arg(&jb).output().unwrap());
    assert_eq!(v["distance"], 1.0);
    // Dimension 1: one loop (1.5, ∞→0) against none: to the diagonal, 0.75.
    let v = json_of(
        &bin()
            .arg("distance")
            .arg(&ja)
            .arg(&jb)
            .args(["--dimension", "1"])
            .output()
            .unwrap(),
    );
    assert_eq!(v["distance"], 0.75);
    let out = bin()
        .arg("distance")
        .arg(&ja)
        .arg(&jb)
        .args(["--dimension", "1", "--essential", "match"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(3),
        "an infinite distance has its own status"
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["distance"], "infinity");
    assert!(String::from_utf8_lossy(&out.stderr).contains("1 and 0 essential points"));
    let v = json_of(
        &bin()
            .arg("distance")
            .arg(&ja)
            .arg(&jb)
            .args(["--metric", "wasserstein", "--p", "2"])
            .output()
            .unwrap(),
    );
    assert_eq!(v["distance"], 1.0);
    let out = bin().arg("distance").arg(&ja).arg(&a).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("is not a diagram file"));
}

/// Runs the binary under `sh` with shell limits first (`ulimit -v KB`, `ulimit -f BLOCKS`).
fn limited(limits: &str, args: &[&str]) -> Output {
    let mut script = format!("{limits}; exec \"$0\"");
    for k in 1..=args.len() {
        script.push_str(&format!(" \"${k}\""));
    }
    Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_persistence"))
        .args(args)
        .output()
        .unwrap()
}

fn one_line_error(out: &Output, needle: &str) {
    assert!(!out.status.success(), "should fail");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "one line, got {err}");
    assert!(err.contains(needle), "expected `{needle}` in {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn sparse_ids_cost_what_occurs_not_the_largest() {
    // The old reader sized tables by the largest id: 24 GB for this one edge.
    let sparse = write(
        "sparse.csv",
        "source,target,weight\n0,3000000000,1.0\n3000000000,9223372036854775807,2.0\n",
    );
    let path = sparse.to_str().unwrap();
    let out = limited("ulimit -v 400000", &["diagram", path]);
    let v = json_of(&out);
    assert_eq!(v["vertices"], 3, "the ids that occur");
    assert_eq!(v["total_persistence"], json!([2.0, 0.0]));
    // --vertices declares ids 0..N without allocating them.
    let out = limited(
        "ulimit -v 400000",
        &["diagram", path, "--vertices", "9223372036854775808"],
    );
    assert_eq!(json_of(&out)["vertices"], 9223372036854775808u64);
    let out = bin()
        .args(["diagram", path, "--vertices", "3000000000"])
        .output()
        .unwrap();
    one_line_error(
        &out,
        "line 2: vertex id 3000000000 is not below --vertices 3000000000",
    );
    // Messages name vertices by their ids.
    let twice = write(
        "sparse-twice.csv",
        "source,target,weight\n0,3000000000,1.0\n3000000000,0,2.0\n",
    );
    let out = bin().arg("diagram").arg(&twice).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 3: 3000000000-0 as on line 2"), "{err}");
    let self_loop = write(
        "sparse-loop.csv",
        "source,target,weight\n5000000000,5000000000,1\n",
    );
    let out = bin().arg("diagram").arg(&self_loop).output().unwrap();
    one_line_error(&out, "line 2: self-loop on vertex 5000000000");
}

#[test]
fn absurd_requests_are_refused_before_reading() {
    let path = write("absurd.csv", EXAMPLE);
    let path = path.to_str().unwrap();
    for (args, needle) in [
        (
            ["--vertices", "9223372036854775809"],
            "--vertices 9223372036854775809",
        ),
        (["--vertices", "-3"], "--vertices -3"),
        (
            ["--betti-grid", "100000000000"],
            "--betti-grid 100000000000",
        ),
    ] {
        let out = limited(
            "ulimit -v 400000",
            &[&["diagram", path][..], &args[..]].concat(),
        );
        one_line_error(&out, needle);
    }
}

#[test]
fn bom_and_quoted_fields() {
    let path = write(
        "bom.csv",
        "\u{feff}\"source\",\"target\",\"weight\"\r\n\"0\",\"1\",\"5.0\"\r\n2,3,\" 4.0\"\r\n1,2,2.0\r\n\"0\",2,1.5\r\n",
    );
    let v = json_of(&bin().arg("diagram").arg(&path).output().unwrap());
    assert_eq!(v["total_persistence"], json!([7.0, 1.5]));
    let bad = write(
        "bom-bad.csv",
        "\u{feff}source,target,weight\r\n\r\n0,1,\"x,y\"\r\n",
    );
    let out = bin().arg("diagram").arg(&bad).output().unwrap();
    one_line_error(&out, "bom-bad.csv, line 3: unparsable weight `x,y`");
}

#[test]
fn parallel_edges_counted_warned_and_handled_by_policy() {
    // A path listed in both directions, then a triangle closed by row 4.
    let text = "source,target,weight\n0,1,5\n1,0,4\n1,2,3\n2,1,3\n2,0,2\n";
    let path = write("both-ways.csv", text);
    let out = bin().arg("diagram").arg(&path).output().unwrap();
    let v = json_of(&out);
    assert_eq!(v["parallel_edges"], 2);
    assert_eq!(v["parallel"], "keep");
    assert_eq!(
        v["total_persistence"][1], 9.0,
        "keep: each copy closes a loop (4 + 3 + 2)"
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("2 parallel edge(s)") && err.contains("the first on line 3: 1-0 as on line 2"),
        "{err}"
    );
    let out = bin()
        .arg("diagram")
        .arg(&path)
        .args(["--parallel", "first", "--cycles"])
        .output()
        .unwrap();
    let v = json_of(&out);
    assert_eq!(v["parallel_edges"], 2);
    assert_eq!(v["edges"], 3);
    assert_eq!(
        v["total_persistence"][1], 2.0,
        "first: only the triangle's loop"
    );
    // Cycles name data rows of the input, the left-out rows 1 and 3 included in the count.
    let cycle = &v["diagrams"][1]["pairs"][0]["cycle"];
    let mut rows: Vec<u64> = cycle
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect();
    assert_eq!(rows[0], 4, "starts with the birth edge");
    rows.sort_unstable();
    assert_eq!(rows, [0, 2, 4]);
    let out = bin()
        .arg("diagram")
        .arg(&path)
        .args(["--parallel", "error"])
        .output()
        .unwrap();
    one_line_error(&out, "both-ways.csv, line 3: edge 1-0 repeats line 2");
    // Periodic: the same shift up to reversal is parallel, another image is not.
    let ring = "source,target,weight,shift_x\n0,1,3,1\n1,0,2,-1\n0,1,1,0\n";
    let path = write("images.csv", ring);
    let v = json_of(&bin().arg("diagram").arg(&path).output().unwrap());
    assert_eq!(v["parallel_edges"], 1);
}

#[test]
fn overflowing_total_persistence_is_infinity_not_null() {
    let path = write(
        "huge.csv",
        "source,target,weight\n0,1,1.7e308\n1,2,-1.7e308\n",
    );
    let out = bin()
        .arg("diagram")
        .arg(&path)
        .args(["--floor", "-inf", "--betti-grid", "3"])
        .output()
        .unwrap();
    let v = json_of(&out);
    assert_eq!(v["total_persistence"], json!(["infinity", 0.0]));
    assert_eq!(v["floor"], Value::Null, "no floor");
    assert_eq!(
        v["betti_curve"]["thresholds"],
        json!([1.7e308, 0.0, -1.7e308])
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("dimension 0 exceeds the largest f64"), "{err}");
    // Such a file is still a diagram file.
    let json = path.with_extension("json");
    let out = bin()
        .arg("diagram")
        .arg(&path)
        .args(["--floor", "-inf", "-o"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success());
    let v = json_of(
        &bin()
            .arg("distance")
            .arg(&json)
            .arg(&json)
            .output()
            .unwrap(),
    );
    assert_eq!(v["distance"], 0.0);
}

#[test]
fn negative_values_without_equals() {
    let path = write(
        "negative.csv",
        "source,target,weight\n0,1,-0.5\n1,2,-2\n2,0,-3\n",
    );
    let v = json_of(
        &bin()
            .arg("diagram")
            .arg(&path)
            .args(["--floor", "-1"])
            .output()
            .unwrap(),
    );
    assert_eq!(v["floor"], -1.0);
    assert_eq!(v["excluded_edges"], 2);
    let v = json_of(
        &bin()
            .arg("diagram")
            .arg(&path)
            .args(["--floor", "-inf"])
            .output()
            .unwrap(),
    );
    assert_eq!(v["end"], -3.0);
    assert_eq!(v["excluded_edges"], 0);
    let v = json_of(
        &bin()
            .arg("diagram")
            .arg(&path)
            .args(["--order", "sublevel", "--ceiling", "-1"])
            .output()
            .unwrap(),
    );
    assert_eq!(v["ceiling"], -1.0);
    assert_eq!(v["edges"], 2);
}

#[test]
fn compact_and_pretty_json_agree() {
    let path = write("pretty.csv", EXAMPLE);
    let compact = bin().arg("diagram").arg(&path).output().unwrap();
    let pretty = bin()
        .arg("diagram")
        .arg(&path)
        .arg("--pretty")
        .output()
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&compact.stdout).lines().count(), 1);
    assert!(String::from_utf8_lossy(&pretty.stdout).lines().count() > 10);
    assert_eq!(json_of(&compact), json_of(&pretty));
}

fn leftovers(dir: &std::path::Path, stem: &str) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(stem))
        .collect()
}

#[test]
fn output_files_are_complete_or_absent() {
    let bad = write("atomic-bad.csv", "source,target,weight\n0,1,1\n1,2,x\n");
    let dir = bad.parent().unwrap().to_path_buf();
    let target = dir.join("atomic-out.json");
    let out = bin()
        .arg("diagram")
        .arg(&bad)
        .arg("-o")
        .arg(&target)
        .output()
        .unwrap();
    one_line_error(&out, "line 3");
    assert!(leftovers(&dir, "atomic-out").is_empty());
    // A write that fails half-way (file size limit) leaves neither the target nor a part,
    // and an earlier complete file stays as it was.
    std::fs::write(&target, "{\"earlier\": true}\n").unwrap();
    let good = write("atomic-good.csv", EXAMPLE);
    let out = limited(
        "trap '' XFSZ; ulimit -f 1",
        &[
            "diagram",
            good.to_str().unwrap(),
            "--betti-grid",
            "100000",
            "-o",
            target.to_str().unwrap(),
        ],
    );
    one_line_error(&out, "cannot write");
    assert_eq!(
        std::fs::read_to_string(&target).unwrap(),
        "{\"earlier\": true}\n"
    );
    assert_eq!(leftovers(&dir, "atomic-out"), ["atomic-out.json"]);
}

#[test]
fn distance_refuses_what_it_cannot_compare() {
    let csv = write("dr.csv", EXAMPLE);
    let ring = write(
        "dr-ring.csv",
        "source,target,weight,shift_x\n0,1,4,0\n1,2,3,0\n2,0,1,1\n",
    );
    let dir = csv.parent().unwrap();
    let files = [
        ("dr-super.json", &csv, &[][..]),
        ("dr-sub.json", &csv, &["--order", "sublevel"][..]),
        ("dr-periodic.json", &ring, &[][..]),
        ("dr-open.json", &ring, &["--boundary", "open"][..]),
    ];
    for (name, input, extra) in files {
        let out = bin()
            .arg("diagram")
            .arg(input)
            .args(extra)
            .arg("-o")
            .arg(dir.join(name))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let distance = |a: &str, b: &str, extra: &[&str]| {
        bin()
            .arg("distance")
            .arg(dir.join(a))
            .arg(dir.join(b))
            .args(extra)
            .output()
            .unwrap()
    };
    one_line_error(
        &distance("dr-super.json", "dr-sub.json", &[]),
        "one filtration order",
    );
    one_line_error(
        &distance("dr-periodic.json", "dr-open.json", &[]),
        "one convention",
    );
    one_line_error(
        &distance("dr-super.json", "dr-super.json", &["--p", "2"]),
        "bottleneck distance has none",
    );
    let v = json_of(&distance(
        "dr-super.json",
        "dr-super.json",
        &["--metric", "wasserstein", "--p", "2"],
    ));
    assert_eq!(v["distance"], 0.0);
    one_line_error(
        &distance(
            "dr-super.json",
            "dr-super.json",
            &["--metric", "wasserstein", "--p", "-1"],
        ),
        "p = -1",
    );
}

#[test]
fn cycles_beyond_the_entry_limit_are_refused_before_anything_is_written() {
    // Two loops: the ring's four edges, and a triangle 0-1-4 (three edges): seven entries.
    let csv = "source,target,weight,shift_x,shift_y\n0,1,4,0,0\n1,2,3,0,0\n2,3,2,0,0\n3,0,1,1,0\n1,4,5,0,0\n4,0,0.5,0,0\n";
    let path = write("limit.csv", csv);
    let out_file = path.with_file_name("limit.json");
    let _ = std::fs::remove_file(&out_file);
    let run = |limit: &str| {
        bin()
            .args(["diagram", "--cycles", "--max-cycle-entries", limit, "-o"])
            .arg(&out_file)
            .arg(&path)
            .output()
            .unwrap()
    };
    let refused = run("6");
    assert_eq!(refused.status.code(), Some(1));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("more than 6 edges") && err.contains("2 of 2 loops"),
        "{err}"
    );
    assert!(!out_file.exists(), "a refusal leaves no output file");
    let ok = run("7");
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let v: Value = serde_json::from_slice(&std::fs::read(&out_file).unwrap()).unwrap();
    let entries: usize = v["diagrams"][1]["pairs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["cycle"].as_array().unwrap().len())
        .sum();
    assert_eq!(entries, 7);
}
