//! The jobs on disk: `<data>/jobs/<id>/` holds `config.json` (the submitted tuning
//! config), `state.json` (its [`Status`]), `log.ndjson`, `checkpoint.json` and
//! `result.json` (the tuned record); `<data>/lock` is held locked by the server using
//! it, and `<data>/server.pid` names that server (informational only).
//! Every file but the log (appended line by line, and cut back to the checkpoint on
//! resume) is written atomically.

use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use tune::TuneSpec;

use super::status::Status;
use app::fsutil::{ensure_dir, write_atomic};
use app::runner::JobFiles;

/// The job directories under `<data>/jobs`.
#[derive(Debug, Clone)]
pub struct Store {
    jobs: PathBuf,
    /// `<data>/lock`, locked exclusively for the store's life.
    _lock: Arc<File>,
}

/// A job read back from disk.
pub struct Stored {
    /// Its status as last saved.
    pub status: Status,
    /// Its config.
    pub spec: TuneSpec,
}

impl Store {
    /// Open (creating) `<data>/jobs`, and claim `<data>` for this process by an
    /// exclusive lock on `<data>/lock`, held as long as the store lives (the kernel drops
    /// it when the process ends, also by `kill -9`): a second server on the same `<data>`
    /// is refused, however close in time the two start. `<data>/server.pid` is written
    /// after the lock is taken and only tells who holds it.
    pub fn open(data: &Path) -> Result<Self> {
        let jobs = data.join("jobs");
        ensure_dir(&jobs)?;
        let lock_path = data.join("lock");
        let lock = OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&lock_path)
            .with_context(|| format!("cannot open {}", lock_path.display()))?;
        let pid_file = data.join("server.pid");
        match lock.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let holder = std::fs::read_to_string(&pid_file)
                    .ok()
                    .and_then(|t| t.trim().parse::<u32>().ok())
                    .map_or(String::new(), |pid| format!(" (pid {pid})"));
                bail!(
                    "{} is in use by another sond serve{holder}: {} is locked; stop it or choose another --data",
                    data.display(),
                    lock_path.display()
                );
            }
            Err(TryLockError::Error(e)) => {
                return Err(e).with_context(|| format!("cannot lock {}", lock_path.display()))
            }
        }
        write_atomic(&pid_file, std::process::id().to_string().as_bytes())?;
        Ok(Self {
            jobs,
            _lock: Arc::new(lock),
        })
    }

    /// Job `id`'s directory.
    pub fn dir(&self, id: &str) -> PathBuf {
        self.jobs.join(id)
    }

    /// The runner's files of job `id`.
    pub fn files(&self, id: &str) -> JobFiles {
        job_files(&self.dir(id))
    }

    /// Create job `status.id`'s directory with its config, then its state (a directory
    /// without `state.json` is an unfinished submission and is ignored on load).
    pub fn create(&self, spec: &TuneSpec, status: &Status) -> Result<()> {
        let dir = self.dir(&status.id);
        ensure_dir(&dir)?;
        let config = serde_json::to_string_pretty(spec)?;
        write_atomic(&dir.join("config.json"), config.as_bytes())?;
        self.save(status)
    }

    /// Save a job's status.
    pub fn save(&self, status: &Status) -> Result<()> {
        let text = serde_json::to_string_pretty(status)?;
        write_atomic(&self.dir(&status.id).join("state.json"), text.as_bytes())
    }

    /// The tuned record of job `id`, as written, if there is one.
    pub fn result(&self, id: &str) -> Option<String> {
        std::fs::read_to_string(self.files(id).record).ok()
    }

    /// The complete lines of job `id`'s log (a line being written is left out).
    pub fn log(&self, id: &str) -> String {
        let mut text = std::fs::read_to_string(self.files(id).log).unwrap_or_default();
        text.truncate(text.rfind('\n').map_or(0, |i| i + 1));
        text
    }

    /// Every job on disk, in id order; a directory that cannot be read is reported on
    /// stderr and skipped.
    pub fn load(&self) -> Result<Vec<Stored>> {
        let mut ids: Vec<String> = std::fs::read_dir(&self.jobs)
            .with_context(|| format!("cannot read {}", self.jobs.display()))?
            .filter_map(|e| e.ok())
            .filter(|e| e.path().is_dir())
            .filter_map(|e| e.file_name().into_string().ok())
            .collect();
        ids.sort();
        let mut out = Vec::new();
        for id in ids {
            let dir = self.dir(&id);
            if !dir.join("state.json").exists() {
                continue;
            }
            match read_job(&dir) {
                Ok(job) => out.push(job),
                Err(e) => eprintln!("sond serve: skipping {}: {e:#}", dir.display()),
            }
        }
        Ok(out)
    }
}

/// The runner's files in a job's directory (the server's and its worker's view).
pub fn job_files(dir: &Path) -> JobFiles {
    JobFiles {
        record: dir.join("result.json"),
        log: dir.join("log.ndjson"),
        checkpoint: dir.join("checkpoint.json"),
        records_from: None, // the service reads no record files
    }
}

fn read_job(dir: &Path) -> Result<Stored> {
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))
    };
    let status: Status = serde_json::from_str(&read("state.json")?).context("state.json")?;
    let spec: TuneSpec = serde_json::from_str(&read("config.json")?).context("config.json")?;
    Ok(Stored { status, spec })
}
