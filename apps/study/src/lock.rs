//! One process per state point: a point's folder holds `point.lock` while a process runs it,
//! so that a second `study` on the same sweep (a second terminal, a Slurm task beside a local
//! run) leaves the point to its holder instead of writing the same files at the same time.
//!
//! The lock names its holder (`pid`, host, start time) and is refreshed every minute while
//! held. A lock is stale, and taken over, when it has not been refreshed for [`STALE_AFTER`]
//! (a lost node, a reused pid after a reboot) or, on the same host, as soon as its process is
//! gone (seen in `/proc`): a run killed with SIGKILL never blocks its point for long. (A
//! holder stopped with SIGSTOP for longer than that loses its lock.)

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, SystemTime};

/// The lock file in a point's folder.
pub const LOCK: &str = "point.lock";

/// How often a held lock is refreshed.
const REFRESH_EVERY: Duration = Duration::from_secs(60);

/// A lock not refreshed for this long is stale.
pub const STALE_AFTER: Duration = Duration::from_secs(600);

/// A held lock; removed when dropped.
#[derive(Debug)]
pub struct PointLock {
    path: PathBuf,
    stop: Option<mpsc::Sender<()>>,
    refresher: Option<std::thread::JoinHandle<()>>,
}

/// Why a point could not be locked.
#[derive(Debug)]
pub enum LockError {
    /// A live process holds it: its lock file's text.
    Held(String),
    /// The lock file could not be written or read.
    Io(std::io::Error),
}

impl PointLock {
    /// Takes the lock of the point folder `dir` (which must exist), taking over a stale one.
    pub fn acquire(dir: &Path) -> Result<PointLock, LockError> {
        let path = dir.join(LOCK);
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let written = writeln!(
                        f,
                        "pid {} on {} since {}",
                        std::process::id(),
                        host(),
                        utc_minute(SystemTime::now())
                    );
                    if let Err(e) = written {
                        // An unreadable lock would hold the point until it went stale.
                        let _ = std::fs::remove_file(&path);
                        return Err(LockError::Io(e));
                    }
                    return Ok(PointLock::hold(path));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let text = std::fs::read_to_string(&path).unwrap_or_default();
                    let modified = std::fs::metadata(&path).and_then(|m| m.modified()).ok();
                    if !is_stale(&text, modified, SystemTime::now()) {
                        return Err(LockError::Held(text.trim().to_string()));
                    }
                    // Stale: remove and try once more (another process may win the race).
                    match std::fs::remove_file(&path) {
                        Ok(()) => {}
                        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                        Err(e) => return Err(LockError::Io(e)),
                    }
                }
                Err(e) => return Err(LockError::Io(e)),
            }
        }
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        Err(LockError::Held(text.trim().to_string()))
    }

    fn hold(path: PathBuf) -> PointLock {
        let (stop, stopped) = mpsc::channel::<()>();
        let touched = path.clone();
        let refresher = std::thread::spawn(move || {
            while let Err(mpsc::RecvTimeoutError::Timeout) = stopped.recv_timeout(REFRESH_EVERY) {
                if let Ok(f) = std::fs::File::options().write(true).open(&touched) {
                    let _ = f.set_modified(SystemTime::now());
                }
            }
        });
        PointLock {
            path,
            stop: Some(stop),
            refresher: Some(refresher),
        }
    }
}

impl Drop for PointLock {
    fn drop(&mut self) {
        drop(self.stop.take());
        if let Some(t) = self.refresher.take() {
            let _ = t.join();
        }
        let _ = std::fs::remove_file(&self.path);
    }
}

/// The holder of the point folder `dir`'s lock (its text, e.g. `pid 4242 on node7 since …`)
/// while that lock is live.
pub fn live_holder(dir: &Path) -> Option<String> {
    let path = dir.join(LOCK);
    let text = std::fs::read_to_string(&path).ok()?;
    let modified = std::fs::metadata(&path).and_then(|m| m.modified()).ok();
    (!is_stale(&text, modified, SystemTime::now())).then(|| text.trim().to_string())
}

/// Whether a lock with this text, last refreshed at `modified`, is stale at `now`.
fn is_stale(text: &str, modified: Option<SystemTime>, now: SystemTime) -> bool {
    let mut words = text.split_whitespace();
    let pid = match (words.next(), words.next()) {
        (Some("pid"), Some(p)) => p.parse::<u32>().ok(),
        _ => None,
    };
    let holder_host = text.split(" on ").nth(1).and_then(|s| s.split(' ').next());
    let unrefreshed = match modified {
        Some(m) => now.duration_since(m).unwrap_or_default() > STALE_AFTER,
        None => true,
    };
    let proc_fs = Path::new("/proc/self").exists();
    let gone = match (pid, holder_host, proc_fs) {
        (Some(pid), Some(h), true) if h == host() => !Path::new(&format!("/proc/{pid}")).exists(),
        _ => false,
    };
    unrefreshed || gone
}

/// This machine's name, as the lock records it.
fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty() && !s.contains(' '))
        .unwrap_or_else(|| "this-host".to_string())
}

/// `t` as `YYYY-MM-DD HH:MM UTC` (the proleptic Gregorian calendar from the day count).
fn utc_minute(t: SystemTime) -> String {
    let secs = t
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rest) = ((secs / 86_400) as i64, secs % 86_400);
    // Days since 0000-03-01, in 400-year eras of 146 097 days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02} UTC",
        rest / 3600,
        rest % 3600 / 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_lock_refuses_a_second_holder_and_is_removed_when_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let lock = PointLock::acquire(dir.path()).unwrap();
        let text = std::fs::read_to_string(dir.path().join(LOCK)).unwrap();
        assert!(
            text.starts_with(&format!("pid {} on ", std::process::id())),
            "{text}"
        );
        match PointLock::acquire(dir.path()) {
            Err(LockError::Held(holder)) => assert_eq!(holder, text.trim()),
            other => panic!("a live holder's lock was taken: {other:?}"),
        }
        assert_eq!(live_holder(dir.path()).as_deref(), Some(text.trim()));
        drop(lock);
        assert!(!dir.path().join(LOCK).exists());
        assert_eq!(live_holder(dir.path()), None);
        let again = PointLock::acquire(dir.path());
        assert!(again.is_ok(), "{again:?}");
    }

    #[test]
    fn a_lock_whose_process_is_gone_or_that_is_not_refreshed_is_stale() {
        let now = SystemTime::now();
        let fresh = Some(now);
        let old = Some(now - STALE_AFTER - Duration::from_secs(1));
        let me = format!("pid {} on {} since 0", std::process::id(), host());
        assert!(!is_stale(&me, fresh, now), "this process is alive");
        assert!(
            is_stale(&me, old, now),
            "a live pid that stopped refreshing (reused)"
        );
        if Path::new("/proc/self").exists() {
            // No process has pid 2^31 - 1 (the kernel's limit is lower).
            let gone = format!("pid 2147483647 on {} since 0", host());
            assert!(is_stale(&gone, fresh, now));
        }
        let elsewhere = "pid 1 on some-other-node since 0";
        assert!(!is_stale(elsewhere, fresh, now), "refreshed a moment ago");
        assert!(is_stale(elsewhere, old, now));
        assert!(is_stale("garbage", old, now) && !is_stale("garbage", fresh, now));
    }

    #[test]
    fn times_read_as_utc_dates() {
        let at = |s: u64| utc_minute(SystemTime::UNIX_EPOCH + Duration::from_secs(s));
        assert_eq!(at(0), "1970-01-01 00:00 UTC");
        // 2000-02-29 (a leap day of a century leap year) 23:59.
        assert_eq!(at(951_868_740), "2000-02-29 23:59 UTC");
        assert_eq!(at(1_797_946_560), "2026-12-22 13:36 UTC");
    }

    #[test]
    fn a_stale_lock_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(LOCK);
        std::fs::write(&path, "pid 1 on some-other-node since 0\n").unwrap();
        let f = std::fs::File::options().write(true).open(&path).unwrap();
        f.set_modified(SystemTime::now() - STALE_AFTER * 2).unwrap();
        drop(f);
        let lock = PointLock::acquire(dir.path()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with(&format!("pid {} ", std::process::id())),
            "{text}"
        );
        drop(lock);
    }
}
