//! What `sond serve` asks of the operating system, all through nix's safe wrappers (no
//! `unsafe` here): a worker process's memory and CPU limits (`setrlimit` on itself,
//! before it reads its job), its death with the server (`PR_SET_PDEATHSIG`), the signal
//! that asks it to stop, the names of the signals that end one, and the server's
//! file-descriptor limit (`RLIMIT_NOFILE`).

use anyhow::{bail, Context, Result};
use nix::sys::resource::{getrlimit, setrlimit, Resource, RLIM_INFINITY};
use nix::sys::signal::{kill, Signal};
use nix::unistd::{getppid, Pid};

/// Bytes in a MiB.
const MIB: u64 = 1 << 20;

/// Limit this process (a worker) to `memory_mib` MiB of data (`RLIMIT_DATA`: heap and
/// private writable mappings; an allocation past it fails and the worker aborts) and
/// `cpu_s` s of CPU time over all its threads (`RLIMIT_CPU`: SIGXCPU at the limit,
/// SIGKILL a second later). 0 leaves that limit as it is. A worker never dumps core
/// (`RLIMIT_CORE` 0: a job killed by a limit leaves no core file behind).
pub fn limit_self(memory_mib: u64, cpu_s: u64) -> Result<()> {
    setrlimit(Resource::RLIMIT_CORE, 0, 0).context("cannot turn the worker's core dumps off")?;
    if memory_mib > 0 {
        let bytes = memory_mib
            .checked_mul(MIB)
            .context("--worker-memory-mib is too large")?;
        setrlimit(Resource::RLIMIT_DATA, bytes, bytes)
            .with_context(|| format!("cannot limit the worker's memory to {memory_mib} MiB"))?;
    }
    if cpu_s > 0 {
        setrlimit(Resource::RLIMIT_CPU, cpu_s, cpu_s.saturating_add(1))
            .with_context(|| format!("cannot limit the worker's CPU time to {cpu_s} s"))?;
    }
    Ok(())
}

/// Have this process (a worker) killed when its parent (the server's thread that
/// started it) ends, so that no orphan goes on writing a job's files under a new
/// server; if the parent `parent` has already gone, fail.
pub fn die_with_parent(parent: u32) -> Result<()> {
    nix::sys::prctl::set_pdeathsig(Signal::SIGKILL)
        .context("cannot tie the worker's life to the server's")?;
    if getppid().as_raw() as i64 != i64::from(parent) {
        bail!("the server (pid {parent}) has gone");
    }
    Ok(())
}

/// Ask process `pid` to stop (SIGINT: a worker then writes its best so far).
pub fn interrupt(pid: u32) {
    if let Ok(raw) = i32::try_from(pid) {
        // It may have ended already: nothing to do then.
        let _ = kill(Pid::from_raw(raw), Signal::SIGINT);
    }
}

/// The name of signal `n` (`SIGKILL`), or `signal n`.
pub fn signal_name(n: i32) -> String {
    Signal::try_from(n).map_or_else(|_| format!("signal {n}"), |s| s.as_str().to_string())
}

/// What a signal ending a worker most likely means.
pub fn signal_meaning(n: i32) -> Option<&'static str> {
    let s = Signal::try_from(n).ok()?;
    Some(match s {
        Signal::SIGXCPU => "its CPU time limit (--worker-cpu-s) was reached",
        Signal::SIGKILL => "killed from outside, e.g. by the out-of-memory killer",
        Signal::SIGABRT => "it aborted, e.g. on a failed allocation under --worker-memory-mib",
        Signal::SIGSEGV | Signal::SIGBUS => "a memory fault",
        Signal::SIGTERM | Signal::SIGINT => "stopped from outside",
        _ => return None,
    })
}

/// The soft limit on this process's open files (`RLIMIT_NOFILE`), if it has one.
pub fn open_file_limit() -> Option<u64> {
    match getrlimit(Resource::RLIMIT_NOFILE) {
        Ok((soft, _)) if soft != RLIM_INFINITY => Some(soft),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signals_are_named_by_their_number() {
        assert_eq!(signal_name(9), "SIGKILL");
        assert_eq!(signal_name(24), "SIGXCPU");
        assert_eq!(signal_name(6), "SIGABRT");
        assert_eq!(signal_name(999), "signal 999");
        assert!(signal_meaning(24).unwrap().contains("--worker-cpu-s"));
        assert_eq!(signal_meaning(999), None);
    }

    /// Against the kernel's own account of the limit, /proc/self/limits.
    #[test]
    fn the_open_file_limit_is_the_kernels() {
        let limits = std::fs::read_to_string("/proc/self/limits").unwrap();
        let line = limits
            .lines()
            .find(|l| l.starts_with("Max open files"))
            .unwrap();
        let soft = line.split_whitespace().nth(3).unwrap();
        assert_eq!(open_file_limit(), soft.parse::<u64>().ok());
    }
}
