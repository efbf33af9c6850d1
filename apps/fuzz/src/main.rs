//! `fuzz-parsers`: runs the harness of the `fuzz_parsers` library over the chosen targets and
//! prints, per target, the inputs run, how many parsed (`ok`), how many were refused (`err`)
//! and the findings. Exit status 0: no finding; 1: findings (saved under `--findings`);
//! 2: a usage error. A hard-cap refusal or a timeout aborts the process with a message naming
//! the target and the saved input.

use clap::Parser;
use fuzz_parsers::alloc::CountingAlloc;
use fuzz_parsers::{targets, Budget, Settings, Target};
use std::path::PathBuf;
use std::time::Duration;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

#[derive(Parser)]
#[command(
    name = "fuzz-parsers",
    about = "Feeds arbitrary and near-valid inputs to every parser of the workspace; a panic or \
             an allocation over the bound is a finding"
)]
struct Cli {
    /// Target to fuzz (repeatable), or `all`. `--list` names them.
    #[arg(long, default_value = "all")]
    target: Vec<String>,
    /// Inputs per target (the seeds included). Default 2000 unless --seconds is given.
    #[arg(long, conflicts_with = "seconds")]
    iterations: Option<u64>,
    /// Seconds in total, shared evenly by the targets.
    #[arg(long)]
    seconds: Option<f64>,
    /// Master seed: the same seed gives the same inputs.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Directory for findings and in-flight inputs (default: a new temporary directory).
    #[arg(long)]
    findings: Option<PathBuf>,
    /// A single parse running longer than this many seconds aborts the run as a finding.
    #[arg(long, default_value_t = 20.0)]
    timeout: f64,
    /// The hard cap on what one parse may hold, in MiB (default 2048). Lower, with a debugger
    /// breaking in `fuzz_parsers::alloc::refused_message`, it shows who asks for a large block.
    #[arg(long, value_name = "MIB")]
    hard_cap_mib: Option<usize>,
    /// Do not shrink findings.
    #[arg(long)]
    no_minimize: bool,
    /// Run the (single) target once on this file and print the outcome.
    #[arg(long, value_name = "FILE")]
    replay: Option<PathBuf>,
    /// Write the chosen targets' seeds to DIR (as TARGET-seed-K.bin) and exit.
    #[arg(long, value_name = "DIR")]
    write_seeds: Option<PathBuf>,
    /// List the targets and exit.
    #[arg(long)]
    list: bool,
}

fn main() {
    let cli = Cli::parse();
    if !fuzz_parsers::alloc::installed() {
        eprintln!("fuzz-parsers: the counting allocator is not installed");
        std::process::exit(2);
    }
    if let Some(mib) = cli.hard_cap_mib {
        fuzz_parsers::alloc::set_hard_cap(mib.saturating_mul(1 << 20));
    }
    let every = targets::all();
    let tests = targets::self_tests();
    if cli.list {
        for t in &every {
            println!("{:<22} {}", t.name, t.about);
        }
        return;
    }
    let mut chosen: Vec<&Target> = Vec::new();
    for name in &cli.target {
        if name == "all" {
            chosen.extend(every.iter());
            continue;
        }
        match every.iter().chain(&tests).find(|t| t.name == name) {
            Some(t) => chosen.push(t),
            None => {
                eprintln!("fuzz-parsers: no target `{name}` (see --list)");
                std::process::exit(2);
            }
        }
    }
    let findings = cli.findings.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("fuzz-parsers-{}", std::process::id()))
    });
    let budget = match (cli.iterations, cli.seconds) {
        (_, Some(s)) if !(s.is_finite() && s > 0.0) => {
            eprintln!("fuzz-parsers: --seconds must be a positive number");
            std::process::exit(2);
        }
        (_, Some(s)) => Budget::Seconds(s / chosen.len().max(1) as f64),
        (Some(n), None) => Budget::Iterations(n),
        (None, None) => Budget::Iterations(2000),
    };
    if !(cli.timeout.is_finite() && cli.timeout > 0.0) {
        eprintln!("fuzz-parsers: --timeout must be a positive number");
        std::process::exit(2);
    }
    let settings = Settings {
        seed: cli.seed,
        budget,
        findings: findings.clone(),
        timeout: Duration::from_secs_f64(cli.timeout),
        minimize: !cli.no_minimize,
        verbose: true,
    };
    if let Some(dir) = &cli.write_seeds {
        if let Err(e) = std::fs::create_dir_all(dir) {
            eprintln!("fuzz-parsers: cannot create {}: {e}", dir.display());
            std::process::exit(2);
        }
        for t in &chosen {
            for (k, seed) in (t.seeds)().iter().enumerate() {
                let path = dir.join(format!("{}-seed-{k}.bin", t.name));
                if let Err(e) = std::fs::write(&path, seed) {
                    eprintln!("fuzz-parsers: cannot write {}: {e}", path.display());
                    std::process::exit(2);
                }
            }
        }
        return;
    }
    if let Some(file) = &cli.replay {
        std::process::exit(replay(&chosen, &settings, file));
    }
    println!(
        "fuzz-parsers: seed {}, {}, findings in {}",
        settings.seed,
        match budget {
            Budget::Iterations(n) => format!("{n} inputs per target"),
            Budget::Seconds(s) => format!("{s:.1} s per target"),
        },
        findings.display()
    );
    let reports = fuzz_parsers::fuzz(&chosen, &settings, true);
    let found: u64 = reports.iter().map(|r| r.finding_inputs).sum();
    let inputs: u64 = reports.iter().map(|r| r.inputs).sum();
    println!("fuzz-parsers: {inputs} inputs, {found} findings");
    std::process::exit(if found > 0 { 1 } else { 0 });
}

fn replay(chosen: &[&Target], settings: &Settings, file: &std::path::Path) -> i32 {
    let [target] = chosen else {
        eprintln!("fuzz-parsers: --replay takes exactly one --target");
        return 2;
    };
    let input = match std::fs::read(file) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("fuzz-parsers: cannot read {}: {e}", file.display());
            return 2;
        }
    };
    let runner = match fuzz_parsers::Runner::new(target, settings) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("fuzz-parsers: cannot prepare: {e}");
            return 2;
        }
    };
    let e = runner.execute(&input);
    match e.result {
        Ok(Ok(())) => println!("{}: ok (peak {} bytes)", target.name, e.peak),
        Ok(Err(m)) => println!("{}: error (peak {} bytes): {m}", target.name, e.peak),
        Err(p) => {
            println!("{}: FINDING: {p}", target.name);
            return 1;
        }
    }
    0
}
