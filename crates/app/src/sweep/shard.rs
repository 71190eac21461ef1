//! Which shard a process runs: `--shard K/N` (K from 1, as a user writes it), or a
//! scheduler's environment: a Slurm job array's `SLURM_ARRAY_TASK_ID` (less
//! `SLURM_ARRAY_TASK_MIN`) of `SLURM_ARRAY_TASK_COUNT` tasks, or a Kubernetes Indexed Job's
//! `JOB_COMPLETION_INDEX` (from 0) of `--shards N` completions (Kubernetes does not export
//! the count). Job `i` of a sweep belongs to shard `i mod N` (0-based); shard `k` of `N` is
//! written `k + 1 of N` in names and messages.

use std::fmt;

use anyhow::{bail, Result};
use sim::limits::MAX_SWEEP_JOBS;

/// One shard of N: `index` from 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// The shard, from 0.
    pub index: usize,
    /// How many shards the sweep is split into.
    pub count: usize,
}

impl Shard {
    /// The whole sweep: shard 1 of 1.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// The shard `index` (from 0) of `count`, both checked.
    pub fn new(index: usize, count: usize) -> Result<Shard, String> {
        if count == 0 || count as u64 > MAX_SWEEP_JOBS {
            return Err(format!(
                "{count} shards: from 1 to {MAX_SWEEP_JOBS} (the most jobs of a sweep)"
            ));
        }
        if index >= count {
            return Err(format!(
                "shard {} of {count} does not exist (shards are 1 … {count})",
                index + 1
            ));
        }
        Ok(Shard { index, count })
    }

    /// Parse `K/N` as a user writes it: K from 1 to N.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (k, n) = s.split_once('/').ok_or_else(|| {
            format!("`{s}` is not of the form K/N (e.g. 2/3: the second of three)")
        })?;
        let num = |t: &str, what: &str| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| format!("`{s}`: {what} `{t}` is not a whole number"))
        };
        let (k, n) = (num(k, "K")?, num(n, "N")?);
        if k == 0 {
            return Err(format!("`{s}`: K counts from 1 (1/{n} is the first shard)"));
        }
        Shard::new(k - 1, n).map_err(|e| format!("`{s}`: {e}"))
    }

    /// Whether job `index` of the sweep is this shard's.
    pub fn holds(&self, job: usize) -> bool {
        job % self.count == self.index
    }

    /// The manifest's file name for sweep `name`: `<name>.shard-K-of-N.json` (K from 1).
    pub fn manifest_name(&self, name: &str) -> String {
        format!("{name}.shard-{}-of-{}.json", self.index + 1, self.count)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "shard {} of {}", self.index + 1, self.count)
    }
}

/// The scheduler's variables that choose a shard, as read from the environment.
#[derive(Debug, Clone, Default)]
pub struct ShardEnv {
    /// `SLURM_ARRAY_TASK_ID`.
    pub slurm_id: Option<String>,
    /// `SLURM_ARRAY_TASK_MIN`.
    pub slurm_min: Option<String>,
    /// `SLURM_ARRAY_TASK_COUNT`.
    pub slurm_count: Option<String>,
    /// `SLURM_ARRAY_TASK_STEP`.
    pub slurm_step: Option<String>,
    /// `JOB_COMPLETION_INDEX` (a Kubernetes Indexed Job).
    pub k8s_index: Option<String>,
}

impl ShardEnv {
    /// The variables of this process's environment.
    pub fn from_process() -> ShardEnv {
        let get = |k: &str| std::env::var(k).ok().filter(|v| !v.trim().is_empty());
        ShardEnv {
            slurm_id: get("SLURM_ARRAY_TASK_ID"),
            slurm_min: get("SLURM_ARRAY_TASK_MIN"),
            slurm_count: get("SLURM_ARRAY_TASK_COUNT"),
            slurm_step: get("SLURM_ARRAY_TASK_STEP"),
            k8s_index: get("JOB_COMPLETION_INDEX"),
        }
    }
}

/// The shard to run and where it came from (for the log line): `--shard` if given (the
/// environment is then not read), else the scheduler's variables, else the whole sweep.
/// `shards` is `--shards N`: required with `JOB_COMPLETION_INDEX`, and where given it must
/// agree with `--shard`'s N and with `SLURM_ARRAY_TASK_COUNT`.
pub fn choose(
    explicit: Option<Shard>,
    shards: Option<usize>,
    env: &ShardEnv,
) -> Result<(Shard, String)> {
    let number = |var: &str, v: &str| -> Result<usize> {
        match v.trim().parse::<usize>() {
            Ok(n) => Ok(n),
            Err(_) => bail!("{var}={v}: not a whole number"),
        }
    };
    if let Some(s) = explicit {
        if let Some(n) = shards.filter(|&n| n != s.count) {
            bail!(
                "--shard {}/{} and --shards {n} disagree on the number of shards",
                s.index + 1,
                s.count
            );
        }
        return Ok((s, format!("--shard {}/{}", s.index + 1, s.count)));
    }
    match (&env.slurm_id, &env.k8s_index) {
        (Some(_), Some(_)) => bail!(
            "both SLURM_ARRAY_TASK_ID and JOB_COMPLETION_INDEX are set: which scheduler runs this? \
             Give --shard K/N"
        ),
        (Some(id), None) => {
            let id = number("SLURM_ARRAY_TASK_ID", id)?;
            let Some(count) = &env.slurm_count else {
                bail!(
                    "SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not (a Slurm older \
                     than 18.08?): give --shard K/N"
                );
            };
            let count = number("SLURM_ARRAY_TASK_COUNT", count)?;
            if let Some(step) = &env.slurm_step {
                if number("SLURM_ARRAY_TASK_STEP", step)? != 1 {
                    bail!(
                        "SLURM_ARRAY_TASK_STEP={step}: the array's task ids must be consecutive \
                         (--array=0-{}, no `:step`)",
                        count.saturating_sub(1)
                    );
                }
            }
            let min = match &env.slurm_min {
                Some(m) => number("SLURM_ARRAY_TASK_MIN", m)?,
                None => 0,
            };
            if id < min {
                bail!("SLURM_ARRAY_TASK_ID={id} is below SLURM_ARRAY_TASK_MIN={min}");
            }
            if let Some(n) = shards.filter(|&n| n != count) {
                bail!("--shards {n} and SLURM_ARRAY_TASK_COUNT={count} disagree");
            }
            let shard = Shard::new(id - min, count).map_err(|e| {
                anyhow::anyhow!(
                    "SLURM_ARRAY_TASK_ID={id} (less SLURM_ARRAY_TASK_MIN={min}) of \
                     SLURM_ARRAY_TASK_COUNT={count}: {e}; the array's ids must be consecutive"
                )
            })?;
            Ok((shard, format!("SLURM_ARRAY_TASK_ID={id}")))
        }
        (None, Some(ix)) => {
            let ix = number("JOB_COMPLETION_INDEX", ix)?;
            let Some(n) = shards else {
                bail!(
                    "JOB_COMPLETION_INDEX={ix} is set but --shards N is not: give the Job's \
                     `completions` as --shards (Kubernetes does not export it)"
                );
            };
            let shard = Shard::new(ix, n)
                .map_err(|e| anyhow::anyhow!("JOB_COMPLETION_INDEX={ix} of --shards {n}: {e}"))?;
            Ok((shard, format!("JOB_COMPLETION_INDEX={ix}")))
        }
        (None, None) => match shards {
            Some(n) if n != 1 => bail!(
                "--shards {n} without --shard K/N, SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX: \
                 which shard is this?"
            ),
            _ => Ok((Shard::ALL, "unsharded".into())),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Environment variables by name.
    type Vars = [(&'static str, &'static str)];

    fn env(vars: &[(&str, &str)]) -> ShardEnv {
        let get = |k: &str| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        };
        ShardEnv {
            slurm_id: get("SLURM_ARRAY_TASK_ID"),
            slurm_min: get("SLURM_ARRAY_TASK_MIN"),
            slurm_count: get("SLURM_ARRAY_TASK_COUNT"),
            slurm_step: get("SLURM_ARRAY_TASK_STEP"),
            k8s_index: get("JOB_COMPLETION_INDEX"),
        }
    }

    fn pick(explicit: Option<&str>, shards: Option<usize>, vars: &[(&str, &str)]) -> Result<Shard> {
        let explicit = explicit.map(|s| Shard::parse(s).unwrap());
        choose(explicit, shards, &env(vars)).map(|(s, _)| s)
    }

    #[test]
    fn k_of_n_is_written_from_one() {
        assert_eq!(Shard::parse("1/3").unwrap(), Shard { index: 0, count: 3 });
        assert_eq!(Shard::parse("3/3").unwrap(), Shard { index: 2, count: 3 });
        for bad in ["0/3", "4/3", "1/0", "3", "a/3", "1/b", "-1/3", "1/100000"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        let s = Shard::parse("2/3").unwrap();
        let mine: Vec<usize> = (0..8).filter(|&i| s.holds(i)).collect();
        assert_eq!(mine, [1, 4, 7]);
        assert_eq!(s.manifest_name("sw"), "sw.shard-2-of-3.json");
    }

    #[test]
    fn every_job_is_in_exactly_one_shard() {
        for n in 1..7 {
            for job in 0..20 {
                let owners = (0..n)
                    .filter(|&k| Shard::new(k, n).unwrap().holds(job))
                    .count();
                assert_eq!(owners, 1, "job {job} of {n} shards");
            }
        }
    }

    #[test]
    fn the_scheduler_environment_chooses_the_shard() {
        let s = |index, count| Shard { index, count };
        // nothing: the whole sweep
        assert_eq!(pick(None, None, &[]).unwrap(), Shard::ALL);
        // Slurm: --array=0-2 and --array=1-3 name the same shards
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        assert_eq!(pick(None, None, &slurm).unwrap(), s(2, 3));
        let from_one = [
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        assert_eq!(pick(None, None, &from_one).unwrap(), s(2, 3));
        assert_eq!(pick(None, Some(3), &slurm).unwrap(), s(2, 3));
        // Kubernetes: the index from 0, the count from --shards
        let k8s = [("JOB_COMPLETION_INDEX", "0")];
        assert_eq!(pick(None, Some(3), &k8s).unwrap(), s(0, 3));
        // --shard wins and the environment is not read
        assert_eq!(pick(Some("1/2"), None, &slurm).unwrap(), s(0, 2));
        // refused, each with a message
        let refused: [(Option<&str>, Option<usize>, &Vars); 9] = [
            (None, None, &k8s),                                // no --shards
            (None, Some(3), &[("JOB_COMPLETION_INDEX", "3")]), // index past the count
            (None, None, &[("SLURM_ARRAY_TASK_ID", "1")]),     // no count
            (None, Some(4), &slurm),                           // --shards disagrees
            (
                None,
                None,
                &[
                    ("SLURM_ARRAY_TASK_ID", "x"),
                    ("SLURM_ARRAY_TASK_COUNT", "3"),
                ],
            ),
            (
                None,
                None,
                &[
                    ("SLURM_ARRAY_TASK_ID", "4"),
                    ("SLURM_ARRAY_TASK_COUNT", "3"),
                    ("SLURM_ARRAY_TASK_STEP", "2"),
                ],
            ),
            (
                None,
                Some(3),
                &[
                    ("SLURM_ARRAY_TASK_ID", "1"),
                    ("SLURM_ARRAY_TASK_COUNT", "3"),
                    ("JOB_COMPLETION_INDEX", "1"),
                ],
            ),
            (Some("1/3"), Some(2), &[]), // --shard and --shards
            (None, Some(3), &[]),        // --shards alone
        ];
        for (explicit, shards, vars) in refused {
            assert!(
                pick(explicit, shards, vars).is_err(),
                "{explicit:?} {shards:?} {vars:?}"
            );
        }
    }
}
