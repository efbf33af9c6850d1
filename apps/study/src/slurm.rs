//! Sweeps as Slurm job arrays: one array task per unfinished state point, each task running
//! `study run-point DIR K` with this very binary, writing into the point's own folder.
//!
//! We do not schedule anything ourselves: the sweep folder (see [`crate::sweep`]) is the
//! source of truth, Slurm only runs the tasks. A submission adds, inside the sweep folder:
//! ```text
//! DIR/slurm/submit-NNN/job.sh       the batch script (also printed by --dry-run)
//! DIR/slurm/submit-NNN/tasks.tsv    array index → point: one "K<TAB>point-folder" line per task
//! DIR/slurm/submit-NNN/job_id       the array's job id, once sbatch accepted it
//! DIR/slurm/submit-NNN/slurm-*.out  Slurm's own task output (only what precedes the redirect)
//! DIR/points/<name>/slurm.queued    "submit-NNN <array index>": submitted, not yet started
//! DIR/points/<name>/slurm.running   "<job>_<task> <host> <start time> <log>": the task runs
//! DIR/points/<name>/slurm-J_T.log   the task's log (stdout and stderr of run-point)
//! ```
//! The array index maps to a point through `tasks.tsv` because a resubmission covers only the
//! points that are not done (and are not queued or running in a job Slurm still knows).
//! A task that ends without `done` leaves `failed` (written by `run-point`, or by the batch
//! script when the process died or Slurm killed it) and its log.
//!
//! The sweep folder must be on storage that every node sees (the tasks read the manifest and
//! write the points there), and the `study` binary must be at the same path on every node.

use crate::network::write_atomic;
use crate::sweep::{PointStatus, StatePoint, Sweep, SweepError, SweepSettings, DONE, FAILED};
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use suspension::error::one_line;

/// Marker of a point submitted to Slurm and not yet started.
pub const QUEUED: &str = "slurm.queued";
/// Marker of a point whose Slurm task is running.
pub const RUNNING: &str = "slurm.running";
/// Folder of the submissions inside the sweep folder.
pub const SLURM_DIR: &str = "slurm";
/// The array-index → point map of a submission.
pub const TASKS: &str = "tasks.tsv";
/// The batch script of a submission.
pub const SCRIPT: &str = "job.sh";
/// The job id of a submission.
pub const JOB_ID: &str = "job_id";

/// Where the points of a sweep run: here (`local`, as many at once as `--jobs`) or as one
/// Slurm job array (`slurm`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Engine {
    /// Independent runs in parallel on this machine.
    #[default]
    Local,
    /// One Slurm job array, one task per unfinished point.
    Slurm,
}

/// What users set on a cluster (the `--engine slurm` options of `study sweep`).
#[derive(Clone, Debug, Default, PartialEq, Eq, clap::Args)]
pub struct SlurmOptions {
    /// Slurm partition (sbatch --partition) [engine slurm].
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit of each task, in Slurm's syntax: 90, 12:00:00, 2-00:00:00 [engine slurm].
    #[arg(long)]
    pub time: Option<String>,
    /// CPUs per task; also the task's thread count [engine slurm].
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: usize,
    /// Memory per task in Slurm's syntax, e.g. 2G [engine slurm].
    #[arg(long)]
    pub mem: Option<String>,
    /// At most this many tasks of the array at once (the %LIMIT of --array; `full` submits one
    /// array per sweep, each with this limit) [engine slurm].
    #[arg(long)]
    pub array_limit: Option<usize>,
    /// Extra sbatch argument, repeatable: --sbatch-arg=--account=abc [engine slurm].
    #[arg(long = "sbatch-arg", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
    /// Write and print the batch script, submit nothing [engine slurm].
    #[arg(long)]
    pub dry_run: bool,
    /// Wait until every task has ended (sbatch --wait), then report [engine slurm].
    #[arg(long)]
    pub wait: bool,
}

/// Why a Slurm submission did not happen or did not succeed.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    /// No usable Slurm on this machine.
    #[error("no Slurm here: {0}; run the sweep on this machine with `--engine local` instead")]
    NoSlurm(String),
    /// The sweep folder or its manifest.
    #[error(transparent)]
    Sweep(#[from] SweepError),
    /// I/O in the sweep folder.
    #[error("{path}: {message}")]
    Io {
        /// Path.
        path: PathBuf,
        /// Message.
        message: String,
    },
    /// Points the simulator refuses; nothing was submitted.
    #[error("nothing submitted: the simulator refuses {0}")]
    Invalid(String),
    /// sbatch refused the job.
    #[error("sbatch refused the job array: {0}")]
    Submit(String),
    /// Some tasks ended without their point done (the others completed).
    #[error(
        "{failed} of {total} tasks of job {job} failed (rerun the same command to resubmit only \
         those):\n{lines}"
    )]
    Failed {
        /// Job id.
        job: String,
        /// Failed tasks.
        failed: usize,
        /// Tasks submitted.
        total: usize,
        /// One line per failed point: message and log.
        lines: String,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SlurmError + '_ {
    move |e| SlurmError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Output of a command run with a time limit; `None` when it could not be started.
struct Ran {
    ok: bool,
    stdout: String,
    stderr: String,
    timed_out: bool,
}

/// Run a short Slurm command, killing it after `limit` (a controller that does not answer
/// makes `sinfo` retry for a long time).
fn run_limited(program: &str, args: &[&str], limit: Duration) -> std::io::Result<Ran> {
    let mut child = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()?;
    let mut out = child.stdout.take();
    let mut err = child.stderr.take();
    let t_out = std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(o) = out.as_mut() {
            let _ = o.read_to_string(&mut s);
        }
        s
    });
    let t_err = std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(e) = err.as_mut() {
            let _ = e.read_to_string(&mut s);
        }
        s
    });
    let t0 = Instant::now();
    let (status, timed_out) = loop {
        if let Some(st) = child.try_wait()? {
            break (Some(st), false);
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break (None, true);
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    Ok(Ran {
        ok: status.is_some_and(|s| s.success()),
        stdout: t_out.join().unwrap_or_default(),
        stderr: t_err.join().unwrap_or_default(),
        timed_out,
    })
}

fn last_line(s: &str) -> String {
    s.lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .trim()
        .to_string()
}

/// Is a usable Slurm here? `sbatch --version` must run and `sinfo` must get an answer from
/// the controller. Returns `sbatch`'s version line.
pub fn check_slurm() -> Result<String, SlurmError> {
    let limit = Duration::from_secs(30);
    let version = match run_limited("sbatch", &["--version"], limit) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(SlurmError::NoSlurm("`sbatch` is not on PATH".into()))
        }
        Err(e) => return Err(SlurmError::NoSlurm(format!("`sbatch` could not run ({e})"))),
        Ok(r) if !r.ok => {
            return Err(SlurmError::NoSlurm(format!(
                "`sbatch --version` failed ({})",
                last_line(&r.stderr)
            )))
        }
        Ok(r) => last_line(&r.stdout),
    };
    match run_limited("sinfo", &["-h", "-o", "%P %a"], limit) {
        Ok(r) if r.ok => Ok(version),
        Ok(r) if r.timed_out => Err(SlurmError::NoSlurm(format!(
            "the Slurm controller did not answer `sinfo` within {} s",
            limit.as_secs()
        ))),
        Ok(r) => Err(SlurmError::NoSlurm(format!(
            "the Slurm controller is not answering (sinfo: {})",
            last_line(&r.stderr)
        ))),
        Err(e) => Err(SlurmError::NoSlurm(format!("`sinfo` could not run ({e})"))),
    }
}

/// Quote a string for a POSIX shell (single quotes).
fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The batch script of one submission: `#SBATCH` lines from the options, then the task body:
/// find the point of `SLURM_ARRAY_TASK_ID` in `tasks`, log into the point's folder, run
/// `EXE run-point SWEEP K`, and leave `failed` (with the log's path) when the task ends
/// without `done`, also when Slurm kills it (time limit, scancel).
pub fn batch_script(
    exe: &Path,
    sweep_dir: &Path,
    submit_dir: &Path,
    tasks: usize,
    opts: &SlurmOptions,
) -> String {
    let name = sweep_dir
        .file_name()
        .map(|n| n.to_string_lossy().replace(char::is_whitespace, "_"))
        .unwrap_or_else(|| "sweep".into());
    let mut s = String::from("#!/bin/bash\n");
    let mut sb = |line: String| {
        s.push_str("#SBATCH ");
        s.push_str(&line);
        s.push('\n');
    };
    sb(format!("--job-name=study-{name}"));
    sb(match opts.array_limit {
        Some(l) => format!("--array=0-{}%{}", tasks.saturating_sub(1), l.max(1)),
        None => format!("--array=0-{}", tasks.saturating_sub(1)),
    });
    sb("--ntasks=1".into());
    sb(format!("--cpus-per-task={}", opts.cpus_per_task.max(1)));
    if let Some(p) = &opts.partition {
        sb(format!("--partition={p}"));
    }
    if let Some(t) = &opts.time {
        sb(format!("--time={t}"));
    }
    if let Some(m) = &opts.mem {
        sb(format!("--mem={m}"));
    }
    sb(format!("--output={}/slurm-%A_%a.out", submit_dir.display()));
    sb(format!("--chdir={}", sweep_dir.display()));
    s.push_str(&format!(
        r#"# Written by `study sweep --engine slurm`: task i of this array runs the state point on
# line i+1 of TASKS (K<TAB>folder) with `study run-point SWEEP K`, logging into the point's
# folder. The sweep folder must be visible from every node.
set -u
STUDY={exe}
SWEEP={sweep}
TASKS={tasks}
line=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" "$TASKS")
K=${{line%%$'\t'*}}
NAME=${{line#*$'\t'}}
if [ -z "$line" ] || [ -z "$K" ] || [ -z "$NAME" ]; then
    echo "study: no point for array index $SLURM_ARRAY_TASK_ID in $TASKS" >&2
    exit 2
fi
POINT="$SWEEP/points/$NAME"
mkdir -p "$POINT" || exit 2
TASK="${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}"
LOG="$POINT/slurm-$TASK.log"
exec >>"$LOG" 2>&1
echo "== study run-point $K ($NAME): Slurm task $TASK on $(hostname) at $(date -Is)"
printf '%s %s %s %s\n' "$TASK" "$(hostname)" "$(date -Is)" "$LOG" >"$POINT/{running}"
rm -f "$POINT/{queued}"
export RAYON_NUM_THREADS="${{SLURM_CPUS_PER_TASK:-1}}"
finish() {{
    rc=$1
    rm -f "$POINT/{running}"
    if [ ! -f "$POINT/{done}" ] && [ ! -f "$POINT/{failed}" ]; then
        # (`study status` and the end of `--wait` name the log beside this message.)
        printf 'Slurm task %s ended without finishing the point (%s)\n' \
            "$TASK" "$2" >"$POINT/{failed}"
    fi
    echo "== exit $rc at $(date -Is)"
    exit "$rc"
}}
trap 'kill -TERM "$child" 2>/dev/null; wait "$child"; finish 143 "killed by a signal: time limit or scancel"' TERM
"$STUDY" run-point "$SWEEP" "$K" &
child=$!
wait "$child"
rc=$?
finish "$rc" "run-point exited with code $rc"
"#,
        exe = sh_quote(&exe.display().to_string()),
        sweep = sh_quote(&sweep_dir.display().to_string()),
        tasks = sh_quote(&submit_dir.join(TASKS).display().to_string()),
        running = RUNNING,
        queued = QUEUED,
        done = DONE,
        failed = FAILED,
    ));
    s
}

/// The `tasks.tsv` text: array index i ↔ line i+1.
pub fn tasks_file(sweep: &Sweep, points: &[usize]) -> String {
    points
        .iter()
        .map(|&k| format!("{k}\t{}\n", sweep.manifest.points[k].dir_name()))
        .collect()
}

/// The newest Slurm task log in the point's folder.
pub fn point_log(sweep: &Sweep, point: &StatePoint) -> Option<PathBuf> {
    let dir = sweep.point_dir(point);
    std::fs::read_dir(&dir)
        .ok()?
        .filter_map(|e| e.ok())
        .filter(|e| {
            let n = e.file_name().to_string_lossy().to_string();
            n.starts_with("slurm-") && n.ends_with(".log")
        })
        .filter_map(|e| Some((e.metadata().ok()?.modified().ok()?, e.path())))
        .max()
        .map(|(_, p)| p)
}

/// Where to look when a point failed: its newest Slurm task log, else its `failed` marker.
pub fn failure_log(sweep: &Sweep, point: &StatePoint) -> PathBuf {
    point_log(sweep, point).unwrap_or_else(|| sweep.point_dir(point).join(FAILED))
}

/// A point's Slurm task as its folder shows it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TaskState {
    /// Submitted (job id once known), not yet started.
    Queued {
        /// `JOB_INDEX`, or the submission folder when the job id is not known.
        job: String,
    },
    /// Running.
    Running {
        /// `JOB_INDEX`.
        job: String,
        /// Host.
        host: String,
        /// Start time.
        since: String,
    },
}

/// The job id of a submission folder (`None` until sbatch accepted it).
fn submission_job(sweep: &Sweep, submit: &str) -> Option<String> {
    let t = std::fs::read_to_string(sweep.dir.join(SLURM_DIR).join(submit).join(JOB_ID)).ok()?;
    let t = t.trim();
    (!t.is_empty()).then(|| t.to_string())
}

/// The point's Slurm task state from its markers (`None` when it is done or has none).
pub fn task_state(sweep: &Sweep, point: &StatePoint) -> Option<TaskState> {
    let dir = sweep.point_dir(point);
    if dir.join(DONE).is_file() {
        return None;
    }
    if let Ok(t) = std::fs::read_to_string(dir.join(RUNNING)) {
        let mut f = t.split_whitespace();
        return Some(TaskState::Running {
            job: f.next().unwrap_or("?").to_string(),
            host: f.next().unwrap_or("?").to_string(),
            since: f.next().unwrap_or("?").to_string(),
        });
    }
    let t = std::fs::read_to_string(dir.join(QUEUED)).ok()?;
    let mut f = t.split_whitespace();
    let submit = f.next().unwrap_or("?").to_string();
    let index = f.next().unwrap_or("?").to_string();
    let job = match submission_job(sweep, &submit) {
        Some(j) => format!("{j}_{index}"),
        None => format!("{submit} index {index}"),
    };
    Some(TaskState::Queued { job })
}

/// `study status` text for a point with a Slurm marker (queued or running), else `None`.
///
/// The markers are the truth while the task lives. A task killed so hard that its batch script
/// could not clean up (SIGKILL, a lost node) leaves its marker behind: when `live` (what
/// [`live_tasks_of`] found in the queue) is known and does not hold the task, the text says so
/// and that rerunning the sweep resubmits the point.
pub fn status_text(sweep: &Sweep, point: &StatePoint, live: Option<&[String]>) -> Option<String> {
    let state = task_state(sweep, point)?;
    let job = match &state {
        TaskState::Queued { job } | TaskState::Running { job, .. } => job,
    };
    if live.is_some_and(|l| !is_live(l, job)) {
        let what = match state {
            TaskState::Queued { .. } => "was queued",
            TaskState::Running { .. } => "was running",
        };
        return Some(format!(
            "stale: Slurm task {job} {what} and is no longer in the queue without having \
             finished (killed hard, or its node lost?); rerun the sweep to resubmit it (log: {})",
            failure_log(sweep, point).display()
        ));
    }
    match state {
        TaskState::Queued { job } => {
            let retry = match sweep.status(point) {
                PointStatus::Failed(m) => {
                    format!("; last attempt failed: {}", m.lines().next().unwrap_or(""))
                }
                _ => String::new(),
            };
            Some(format!("pending (Slurm task {job}){retry}"))
        }
        TaskState::Running { job, host, since } => Some(format!(
            "running (Slurm task {job} on {host} since {since}, {})",
            crate::sweep::progress(&sweep.run_folder(point))
        )),
    }
}

/// Does the queue listing `live` (`JOB_INDEX` ids, or pending ranges `JOB_[a-b]`) hold `task`?
fn is_live(live: &[String], task: &str) -> bool {
    live.iter().any(|l| l == task || is_pending_range(l, task))
}

/// The live tasks of whoever submitted the sweep's pending and running points (the owners of
/// their markers), for `study status`. `None` when no point has a marker, or when `squeue`
/// gives no answer (e.g. status is read on a machine outside the cluster).
pub fn live_tasks_of(sweep: &Sweep) -> Option<Vec<String>> {
    let mut owners: Vec<String> = Vec::new();
    for p in &sweep.manifest.points {
        if task_state(sweep, p).is_none() {
            continue;
        }
        let dir = sweep.point_dir(p);
        for marker in [RUNNING, QUEUED] {
            if let Ok(m) = std::fs::metadata(dir.join(marker)) {
                let owner = marker_owner(&m);
                if !owners.contains(&owner) {
                    owners.push(owner);
                }
            }
        }
    }
    if owners.is_empty() {
        return None;
    }
    let users = format!("--user={}", owners.join(","));
    queue(&[users.as_str(), "-h", "-r", "-o", "%i %T"])
}

#[cfg(unix)]
fn marker_owner(m: &std::fs::Metadata) -> String {
    use std::os::unix::fs::MetadataExt;
    m.uid().to_string()
}

#[cfg(not(unix))]
fn marker_owner(_: &std::fs::Metadata) -> String {
    std::env::var("USER").unwrap_or_default()
}

/// Job array elements Slurm still knows as pending or running (`JOB_INDEX` ids), for not
/// submitting a point twice. `None` when `squeue` gave no answer.
fn live_tasks() -> Option<Vec<String>> {
    queue(&["--me", "-h", "-r", "-o", "%i %T"])
}

/// `squeue ARGS` (printing "id state" lines) → the ids not in a final state.
fn queue(args: &[&str]) -> Option<Vec<String>> {
    let r = run_limited("squeue", args, Duration::from_secs(30)).ok()?;
    if !r.ok {
        return None;
    }
    Some(
        r.stdout
            .lines()
            .filter_map(|l| {
                let mut f = l.split_whitespace();
                let id = f.next()?;
                let st = f.next().unwrap_or("");
                (!matches!(
                    st,
                    "COMPLETED"
                        | "FAILED"
                        | "CANCELLED"
                        | "TIMEOUT"
                        | "OUT_OF_MEMORY"
                        | "NODE_FAIL"
                ))
                .then(|| id.to_string())
            })
            .collect(),
    )
}

/// What a submission plans to run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Plan {
    /// Points to submit, in array order.
    pub points: Vec<usize>,
    /// Points left alone because their task is queued or running in a live job.
    pub in_flight: Vec<(usize, String)>,
    /// Points already done.
    pub done: usize,
}

/// Choose the points to submit: every point not done, except those queued or running in a job
/// Slurm still knows (`live` lists live `JOB_INDEX` ids; markers of jobs Slurm has forgotten
/// are stale: the task was killed hard, or the job cancelled before it started).
pub fn plan(sweep: &Sweep, live: &[String]) -> Plan {
    let mut plan = Plan {
        points: Vec::new(),
        in_flight: Vec::new(),
        done: 0,
    };
    for p in &sweep.manifest.points {
        if sweep.status(p).is_complete() {
            plan.done += 1;
            continue;
        }
        let job = match task_state(sweep, p) {
            Some(TaskState::Queued { job }) | Some(TaskState::Running { job, .. }) => Some(job),
            None => None,
        };
        match job {
            Some(j) if is_live(live, &j) => plan.in_flight.push((p.index, j)),
            _ => plan.points.push(p.index),
        }
    }
    plan
}

/// squeue may print pending array elements as a range `J_[2-5%2]` even with `-r` on some
/// versions: does that cover `J_i`?
fn is_pending_range(live: &str, task: &str) -> bool {
    let (Some((lj, lr)), Some((tj, ti))) = (live.split_once('_'), task.split_once('_')) else {
        return false;
    };
    if lj != tj || !lr.starts_with('[') {
        return false;
    }
    let Ok(i) = ti.parse::<usize>() else {
        return false;
    };
    let body = lr.trim_start_matches('[').trim_end_matches(']');
    let body = body.split('%').next().unwrap_or("");
    body.split(',').any(|part| match part.split_once('-') {
        Some((a, b)) => {
            matches!((a.parse::<usize>(), b.parse::<usize>()), (Ok(a), Ok(b)) if a <= i && i <= b)
        }
        None => part.parse::<usize>() == Ok(i),
    })
}

/// The next free `submit-NNN` name.
fn next_submission(slurm_dir: &Path) -> String {
    let n = std::fs::read_dir(slurm_dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter_map(|e| {
                    e.file_name()
                        .to_string_lossy()
                        .strip_prefix("submit-")
                        .and_then(|s| s.parse::<usize>().ok())
                })
                .max()
                .unwrap_or(0)
        })
        .unwrap_or(0);
    format!("submit-{:03}", n + 1)
}

/// What [`sweep_on_slurm`] did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Submission {
    /// The job id (`None` for a dry run or when nothing was left to submit).
    pub job: Option<String>,
    /// The submission folder (`DIR/slurm/submit-NNN`, or `DIR/slurm/dry-run`).
    pub dir: Option<PathBuf>,
    /// Points submitted, in array order.
    pub points: Vec<usize>,
}

/// `study sweep --engine slurm`: write (or extend) the sweep's manifest, then submit one job
/// array over the points not done and not in flight, each task running `exe run-point DIR K`.
/// With `dry_run` the script is written to `DIR/slurm/dry-run/` and printed; with `wait`,
/// returns when every task has ended, with [`SlurmError::Failed`] when some points failed.
/// Progress lines go to stderr; the job id (or the script) to stdout.
pub fn sweep_on_slurm(
    dir: &Path,
    label: &str,
    settings: SweepSettings,
    states: &[(usize, f64, f64, usize)],
    opts: &SlurmOptions,
    exe: &Path,
) -> Result<Submission, SlurmError> {
    if !opts.dry_run {
        // Before touching the folder: without Slurm nothing is written.
        check_slurm()?;
    }
    let sweep = Sweep::create_or_extend(dir, label, settings, states)?;
    let sweep_dir = std::fs::canonicalize(dir).map_err(io(dir))?;
    let sweep = Sweep {
        dir: sweep_dir.clone(),
        ..sweep
    };
    let live = if opts.dry_run {
        live_tasks().unwrap_or_default()
    } else {
        live_tasks().ok_or_else(|| SlurmError::NoSlurm("`squeue --me` gave no answer".into()))?
    };
    let plan = plan(&sweep, &live);
    let total = sweep.manifest.points.len();
    for (k, j) in &plan.in_flight {
        eprintln!("point {k} is already queued or running as Slurm task {j}: left alone");
    }
    if plan.points.is_empty() {
        eprintln!(
            "sweep {}: nothing to submit ({} of {total} points done, {} in flight); \
             `study status {}` shows each point",
            sweep_dir.display(),
            plan.done,
            plan.in_flight.len(),
            sweep_dir.display()
        );
        return Ok(Submission {
            job: None,
            dir: None,
            points: Vec::new(),
        });
    }
    let bad: Vec<String> = plan
        .points
        .iter()
        .filter_map(|&k| {
            let p = &sweep.manifest.points[k];
            crate::simulator::suspension_config(p, &sweep.manifest.settings)
                .err()
                .map(|e| format!("point {k} ({}): {}", p.dir_name(), one_line(e.as_ref())))
        })
        .collect();
    if !bad.is_empty() {
        return Err(SlurmError::Invalid(bad.join("; ")));
    }

    let slurm_dir = sweep_dir.join(SLURM_DIR);
    std::fs::create_dir_all(&slurm_dir).map_err(io(&slurm_dir))?;
    let submit_name = if opts.dry_run {
        "dry-run".to_string()
    } else {
        next_submission(&slurm_dir)
    };
    let submit_dir = slurm_dir.join(&submit_name);
    std::fs::create_dir_all(&submit_dir).map_err(io(&submit_dir))?;
    let script = batch_script(exe, &sweep_dir, &submit_dir, plan.points.len(), opts);
    let script_path = submit_dir.join(SCRIPT);
    write_atomic(&script_path, script.as_bytes()).map_err(io(&script_path))?;
    let tasks_path = submit_dir.join(TASKS);
    write_atomic(&tasks_path, tasks_file(&sweep, &plan.points).as_bytes())
        .map_err(io(&tasks_path))?;

    let mut args: Vec<String> = vec!["--parsable".into()];
    if opts.wait {
        args.push("--wait".into());
    }
    args.extend(opts.sbatch_args.iter().cloned());
    args.push(script_path.display().to_string());

    if opts.dry_run {
        println!("{script}");
        eprintln!(
            "dry run: nothing submitted. {} of {total} points would run (array index → point in {}); \
             the script is {}; submit it yourself with: sbatch {}",
            plan.points.len(),
            tasks_path.display(),
            script_path.display(),
            args.iter().map(|a| sh_quote(a)).collect::<Vec<_>>().join(" ")
        );
        return Ok(Submission {
            job: None,
            dir: Some(submit_dir),
            points: plan.points,
        });
    }

    // Mark the points queued before sbatch answers: a task may start (and clear its marker)
    // before sbatch returns.
    for (i, &k) in plan.points.iter().enumerate() {
        let d = sweep.point_dir(&sweep.manifest.points[k]);
        std::fs::create_dir_all(&d).map_err(io(&d))?;
        let m = d.join(QUEUED);
        crate::network::write_atomic(&m, format!("{submit_name} {i}\n").as_bytes())
            .map_err(io(&m))?;
    }
    let unmark = || {
        for &k in &plan.points {
            let _ = std::fs::remove_file(sweep.point_dir(&sweep.manifest.points[k]).join(QUEUED));
        }
    };
    let mut child = match Command::new("sbatch")
        .args(&args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
    {
        Ok(c) => c,
        Err(e) => {
            unmark();
            return Err(SlurmError::NoSlurm(format!("`sbatch` could not run ({e})")));
        }
    };
    let mut err_pipe = child.stderr.take();
    let err_thread = std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(e) = err_pipe.as_mut() {
            let _ = e.read_to_string(&mut s);
        }
        s
    });
    // The job id comes first (--parsable: "id" or "id;cluster"), long before --wait returns.
    let mut job = None;
    if let Some(out) = child.stdout.take() {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            let id = line.split(';').next().unwrap_or("").trim().to_string();
            if job.is_none() && !id.is_empty() && id.chars().all(|c| c.is_ascii_digit()) {
                let p = submit_dir.join(JOB_ID);
                crate::network::write_atomic(&p, format!("{id}\n").as_bytes()).map_err(io(&p))?;
                println!("{id}");
                eprintln!(
                    "submitted Slurm job {id}: {} task(s) for {} of {total} points{}; \
                     watch with `study status {}` (or `squeue --me`)",
                    plan.points.len(),
                    plan.points.len(),
                    if opts.wait {
                        "; waiting for it to end"
                    } else {
                        ""
                    },
                    sweep_dir.display()
                );
                job = Some(id);
            }
        }
    }
    let status = child.wait().map_err(io(&script_path))?;
    let stderr = err_thread.join().unwrap_or_default();
    let Some(job) = job else {
        unmark();
        let msg = last_line(&stderr);
        let lower = msg.to_lowercase();
        if lower.contains("unable to contact")
            || lower.contains("could not establish a configuration")
            || lower.contains("connection refused")
            || lower.contains("socket timed out")
        {
            return Err(SlurmError::NoSlurm(format!(
                "the Slurm controller is not answering (sbatch: {msg})"
            )));
        }
        return Err(SlurmError::Submit(if msg.is_empty() {
            format!("sbatch exited with {status} and printed no job id")
        } else {
            msg
        }));
    };
    let submission = Submission {
        job: Some(job.clone()),
        dir: Some(submit_dir),
        points: plan.points,
    };
    if !opts.wait {
        return Ok(submission);
    }

    // --wait: the array ended. What the folders say is the truth (sbatch's code is the
    // highest task exit code).
    let sweep = Sweep::open(&sweep_dir)?;
    let mut lines = Vec::new();
    for &k in &submission.points {
        let p = &sweep.manifest.points[k];
        match sweep.status(p) {
            // A jammed point is a result: its task is done.
            PointStatus::Done | PointStatus::Jammed(_) => {}
            PointStatus::Failed(m) => lines.push(format!(
                "  point {k} ({}): {} (log: {})",
                p.dir_name(),
                m.lines().next().unwrap_or("").trim(),
                failure_log(&sweep, p).display()
            )),
            other => lines.push(format!(
                "  point {k} ({}): ended {} without `done` (log: {})",
                p.dir_name(),
                format!("{other:?}").to_lowercase(),
                failure_log(&sweep, p).display()
            )),
        }
    }
    let _ = sweep.write_summary();
    eprintln!(
        "Slurm job {job} ended (sbatch exit: {}): {} of {} tasks done; summary.csv written",
        status.code().map_or("signal".into(), |c| c.to_string()),
        submission.points.len() - lines.len(),
        submission.points.len()
    );
    if !lines.is_empty() {
        return Err(SlurmError::Failed {
            job,
            failed: lines.len(),
            total: submission.points.len(),
            lines: lines.join("\n"),
        });
    }
    Ok(submission)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts() -> SlurmOptions {
        SlurmOptions {
            cpus_per_task: 2,
            ..Default::default()
        }
    }

    #[test]
    fn script_has_the_array_and_the_options() {
        let o = SlurmOptions {
            partition: Some("long".into()),
            time: Some("2-00:00:00".into()),
            mem: Some("4G".into()),
            array_limit: Some(10),
            ..opts()
        };
        let s = batch_script(
            Path::new("/opt/bin/study"),
            Path::new("/shared/my sweep"),
            Path::new("/shared/my sweep/slurm/submit-001"),
            37,
            &o,
        );
        assert!(s.starts_with("#!/bin/bash\n"));
        for want in [
            "#SBATCH --array=0-36%10\n",
            "#SBATCH --cpus-per-task=2\n",
            "#SBATCH --partition=long\n",
            "#SBATCH --time=2-00:00:00\n",
            "#SBATCH --mem=4G\n",
            "#SBATCH --job-name=study-my_sweep\n",
            "STUDY='/opt/bin/study'\n",
            "SWEEP='/shared/my sweep'\n",
            "TASKS='/shared/my sweep/slurm/submit-001/tasks.tsv'\n",
            "\"$STUDY\" run-point \"$SWEEP\" \"$K\" &",
        ] {
            assert!(s.contains(want), "missing {want:?} in\n{s}");
        }
        let plain = batch_script(
            Path::new("/b/study"),
            Path::new("/d"),
            Path::new("/d/slurm/submit-002"),
            1,
            &opts(),
        );
        assert!(plain.contains("#SBATCH --array=0-0\n"));
        assert!(!plain.contains("--partition"));
        assert!(!plain.contains("--time="));
    }

    #[test]
    fn quoting_survives_single_quotes() {
        assert_eq!(sh_quote("a'b"), r"'a'\''b'");
        assert_eq!(sh_quote("/x y"), "'/x y'");
    }

    #[test]
    fn pending_ranges() {
        assert!(is_pending_range("12_[2-5%2]", "12_3"));
        assert!(is_pending_range("12_[0,4-6]", "12_4"));
        assert!(is_pending_range("12_[0,4-6]", "12_0"));
        assert!(!is_pending_range("12_[0,4-6]", "12_3"));
        assert!(!is_pending_range("13_[0-9]", "12_3"));
        assert!(!is_pending_range("12_3", "12_3"));
    }

    fn settings() -> SweepSettings {
        SweepSettings {
            strain: 0.1,
            frame_every: 0.05,
            fidelity: suspension::Fidelity::Drag,
            transient: 0.0,
            triangles: false,
            seed: 1,
            disp_max: None,
            tolerance: None,
            force_scale: Default::default(),
            integrator: Default::default(),
        }
    }

    #[test]
    fn plan_skips_done_and_live_points_but_not_stale_ones() {
        let dir = tempfile::tempdir().unwrap();
        let states = crate::sweep::grid(&[2], &[0.7], &[1.0, 2.0, 3.0, 4.0, 5.0], &[16]);
        let sweep = Sweep::create_or_extend(dir.path(), "t", settings(), &states).unwrap();
        let pd = |k: usize| sweep.point_dir(&sweep.manifest.points[k]);
        for k in 0..5 {
            std::fs::create_dir_all(pd(k)).unwrap();
        }
        // 0 done, 1 failed, 2 queued in a live job, 3 running in a forgotten (stale) job, 4
        // done as jammed (a result: not submitted again).
        std::fs::write(pd(0).join(DONE), "").unwrap();
        std::fs::write(pd(4).join(crate::sweep::JAMMED), "jammed at strain 0.04\n").unwrap();
        std::fs::write(pd(4).join(DONE), "").unwrap();
        std::fs::write(pd(1).join(FAILED), "boom").unwrap();
        let sub = dir.path().join(SLURM_DIR).join("submit-001");
        std::fs::create_dir_all(&sub).unwrap();
        std::fs::write(sub.join(JOB_ID), "41\n").unwrap();
        std::fs::write(pd(2).join(QUEUED), "submit-001 1\n").unwrap();
        std::fs::write(
            pd(3).join(RUNNING),
            "40_0 node1 2024-01-01T00:00:00 /x.log\n",
        )
        .unwrap();
        let p = plan(&sweep, &["41_1".to_string()]);
        assert_eq!(p.done, 2);
        assert_eq!(p.points, vec![1, 3]);
        assert_eq!(p.in_flight, vec![(2, "41_1".to_string())]);
        // Nothing live: everything not done goes.
        assert_eq!(plan(&sweep, &[]).points, vec![1, 2, 3]);
        assert_eq!(
            task_state(&sweep, &sweep.manifest.points[2]),
            Some(TaskState::Queued { job: "41_1".into() })
        );
        assert_eq!(task_state(&sweep, &sweep.manifest.points[0]), None);
        let text = status_text(&sweep, &sweep.manifest.points[3], None).unwrap();
        assert!(
            text.starts_with("running (Slurm task 40_0 on node1"),
            "{text}"
        );
        // With the queue known: 41_1 is live, 40_0 is not (stale), a range covers 41_1 too.
        let live = ["41_1".to_string()];
        let text = status_text(&sweep, &sweep.manifest.points[3], Some(&live)).unwrap();
        assert!(
            text.starts_with("stale: Slurm task 40_0 was running"),
            "{text}"
        );
        assert!(text.contains("rerun the sweep"), "{text}");
        let text = status_text(&sweep, &sweep.manifest.points[2], Some(&live)).unwrap();
        assert_eq!(text, "pending (Slurm task 41_1)");
        let range = ["41_[0-3]".to_string()];
        let text = status_text(&sweep, &sweep.manifest.points[2], Some(&range)).unwrap();
        assert_eq!(text, "pending (Slurm task 41_1)");
        assert!(status_text(&sweep, &sweep.manifest.points[0], Some(&live)).is_none());
        assert_eq!(
            tasks_file(&sweep, &[1, 3]),
            format!(
                "1\t{}\n3\t{}\n",
                sweep.manifest.points[1].dir_name(),
                sweep.manifest.points[3].dir_name()
            )
        );
    }

    #[test]
    fn submission_names_count_up() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(next_submission(dir.path()), "submit-001");
        std::fs::create_dir_all(dir.path().join("submit-007")).unwrap();
        std::fs::create_dir_all(dir.path().join("dry-run")).unwrap();
        assert_eq!(next_submission(dir.path()), "submit-008");
    }
}
