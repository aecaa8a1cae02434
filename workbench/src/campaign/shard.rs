//! Shards: one campaign split across processes or machines.
//!
//! Shard i/n runs the trials k of 0..N with k mod n = i (a stride, not blocks), so every
//! shard samples the whole range and an early-finished shard is already a fair sample.
//! The index comes from `--shard i/n`, or from the scheduler's environment: a Slurm job
//! array, or a Kubernetes Indexed Job with `--shards n`.

use serde::{Deserialize, Serialize};

use super::Error;

/// Shard `index` of `count` (0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, 0..count.
    pub index: u64,
    /// How many shards the campaign is split into.
    pub count: u64,
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// The whole campaign as one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index` of `count`, refusing `count` 0 and `index` ≥ `count`.
    pub fn new(index: u64, count: u64) -> Result<Shard, String> {
        if count == 0 {
            Err("the shard count must be at least 1".to_string())
        } else if index >= count {
            Err(format!(
                "index {index} is not below the count {count} (indices are 0-based)"
            ))
        } else {
            Ok(Shard { index, count })
        }
    }

    /// Parses `i/n`.
    pub fn parse(text: &str) -> Result<Shard, Error> {
        let refuse = |why: String| Error::BadShard {
            text: text.to_string(),
            why,
        };
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| refuse("not i/n".to_string()))?;
        let number = |s: &str| {
            s.trim()
                .parse::<u64>()
                .map_err(|_| refuse(format!("'{s}' is not a whole number")))
        };
        Shard::new(number(i)?, number(n)?).map_err(refuse)
    }

    /// Whether trial `index` belongs to this shard.
    pub fn contains(self, index: u64) -> bool {
        index % self.count == self.index
    }

    /// This shard's trials of a campaign of `trials`, ascending.
    pub fn trials(self, trials: u64) -> impl Iterator<Item = u64> {
        (self.index..trials).step_by(usize::try_from(self.count).unwrap_or(usize::MAX))
    }

    /// How many trials of a campaign of `trials` this shard runs.
    pub fn trial_count(self, trials: u64) -> u64 {
        trials.saturating_sub(self.index).div_ceil(self.count)
    }

    /// The shard a run flies: `--shard i/n` (`shard`) when given, else the one the
    /// environment names (see [`Shard::from_env`]), else the whole campaign. A `--shards`
    /// beside `--shard` must agree with its n.
    pub fn resolve(
        shard: Option<&str>,
        shards: Option<u64>,
        env: &dyn Fn(&str) -> Option<String>,
    ) -> Result<Shard, Error> {
        let Some(text) = shard else {
            return Ok(Shard::from_env(env, shards)?.unwrap_or(Shard::WHOLE));
        };
        let shard = Shard::parse(text)?;
        match shards {
            Some(n) if n != shard.count => Err(Error::BadShard {
                text: text.to_string(),
                why: format!("--shards says {n} shards"),
            }),
            _ => Ok(shard),
        }
    }

    /// The shard the scheduler's environment names, `None` when it names none (the whole
    /// campaign). `env` looks a variable up (`|k| std::env::var(k).ok()` in a process);
    /// `shards` is `--shards n`. Slurm arrays give the index and count themselves
    /// (`--array=MIN-MAX:STEP`: index (ID − MIN) / STEP of COUNT); a Kubernetes Indexed Job
    /// gives only `JOB_COMPLETION_INDEX`, so it needs `--shards` (its `completions`). Slurm
    /// is read first when both are set.
    pub fn from_env(
        env: &dyn Fn(&str) -> Option<String>,
        shards: Option<u64>,
    ) -> Result<Option<Shard>, Error> {
        if let Some(id) = number(env, "SLURM_ARRAY_TASK_ID")? {
            return slurm(env, id, shards).map(Some);
        }
        if let Some(index) = number(env, "JOB_COMPLETION_INDEX")? {
            let count = shards.ok_or_else(|| Error::Environment {
                var: "JOB_COMPLETION_INDEX",
                why: format!("is {index}, but --shards n (the Job's completions) is not given"),
            })?;
            return Shard::new(index, count)
                .map(Some)
                .map_err(|why| Error::Environment {
                    var: "JOB_COMPLETION_INDEX",
                    why: format!("with --shards {count}: {why}"),
                });
        }
        match shards {
            Some(n) => Err(Error::Environment {
                var: "--shards",
                why: format!(
                    "{n} is given but neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is \
                     set (use --shard i/n)"
                ),
            }),
            None => Ok(None),
        }
    }
}

fn slurm(
    env: &dyn Fn(&str) -> Option<String>,
    id: u64,
    shards: Option<u64>,
) -> Result<Shard, Error> {
    let refuse = |var, why| Error::Environment { var, why };
    let count = number(env, "SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
        refuse(
            "SLURM_ARRAY_TASK_COUNT",
            "is not set, but SLURM_ARRAY_TASK_ID is".to_string(),
        )
    })?;
    // Slurm sets MIN and STEP for every array; 0 and 1 are what `--array=0-N` means.
    let min = number(env, "SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
    let step = number(env, "SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
    if step == 0 {
        return Err(refuse("SLURM_ARRAY_TASK_STEP", "is 0".to_string()));
    }
    if id < min || !(id - min).is_multiple_of(step) {
        return Err(refuse(
            "SLURM_ARRAY_TASK_ID",
            format!(
                "{id} is not MIN + k·STEP ({min} + k·{step}): an array given as a list \
                 cannot be mapped to shards, use --array=MIN-MAX[:STEP]"
            ),
        ));
    }
    if let Some(n) = shards.filter(|&n| n != count) {
        return Err(refuse(
            "SLURM_ARRAY_TASK_COUNT",
            format!("is {count}, but --shards says {n}"),
        ));
    }
    Shard::new((id - min) / step, count)
        .map_err(|why| refuse("SLURM_ARRAY_TASK_ID", format!("{id}: {why}")))
}

fn number(env: &dyn Fn(&str) -> Option<String>, var: &'static str) -> Result<Option<u64>, Error> {
    let Some(text) = env(var) else {
        return Ok(None);
    };
    text.trim()
        .parse::<u64>()
        .map(Some)
        .map_err(|_| Error::Environment {
            var,
            why: format!("'{text}' is not a whole number"),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn env_of(vars: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let vars: BTreeMap<String, String> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| vars.get(k).cloned()
    }

    fn shard_of(vars: &[(&str, &str)], shards: Option<u64>) -> Result<Option<Shard>, String> {
        Shard::from_env(&env_of(vars), shards).map_err(|e| e.to_string())
    }

    #[test]
    fn parses_i_of_n_and_refuses_the_impossible() {
        assert_eq!(Shard::parse("3/8").unwrap(), Shard { index: 3, count: 8 });
        assert_eq!(Shard::parse("0/1").unwrap(), Shard::WHOLE);
        assert!(
            Shard::parse("8/8")
                .unwrap_err()
                .to_string()
                .contains("0-based")
        );
        assert!(
            Shard::parse("0/0")
                .unwrap_err()
                .to_string()
                .contains("at least 1")
        );
        assert!(
            Shard::parse("3")
                .unwrap_err()
                .to_string()
                .contains("not i/n")
        );
        assert!(
            Shard::parse("-1/4")
                .unwrap_err()
                .to_string()
                .contains("'-1'")
        );
    }

    #[test]
    fn the_partition_covers_every_trial_exactly_once() {
        for trials in [0, 1, 7, 100, 1001] {
            for count in [1, 2, 3, 4, 7, 16, 2000] {
                let mut seen = vec![0u32; trials as usize];
                for index in 0..count {
                    let shard = Shard { index, count };
                    let mine: Vec<u64> = shard.trials(trials).collect();
                    assert_eq!(mine.len() as u64, shard.trial_count(trials));
                    assert!(mine.iter().all(|&k| shard.contains(k)));
                    mine.iter().for_each(|&k| seen[k as usize] += 1);
                }
                assert!(seen.iter().all(|&c| c == 1), "N {trials}, {count} shards");
            }
        }
    }

    #[test]
    fn the_flag_comes_before_the_environment() {
        let slurm = env_of(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        let resolve = |shard, shards| Shard::resolve(shard, shards, &slurm);
        assert_eq!(
            resolve(Some("1/3"), None).unwrap(),
            Shard { index: 1, count: 3 }
        );
        assert_eq!(resolve(None, None).unwrap(), Shard { index: 2, count: 4 });
        let disagree = resolve(Some("1/3"), Some(4)).unwrap_err().to_string();
        assert!(
            disagree.contains("--shard '1/3': --shards says 4"),
            "{disagree}"
        );
        assert_eq!(
            Shard::resolve(None, None, &env_of(&[])).unwrap(),
            Shard::WHOLE
        );
    }

    #[test]
    fn slurm_arrays_name_their_shard() {
        let array = |id: &str| {
            vec![
                ("SLURM_ARRAY_TASK_ID", id.to_string()),
                ("SLURM_ARRAY_TASK_MIN", "1".to_string()),
                ("SLURM_ARRAY_TASK_STEP", "2".to_string()),
                ("SLURM_ARRAY_TASK_COUNT", "5".to_string()),
            ]
        };
        let of = |id: &str, shards| {
            let vars = array(id);
            let vars: Vec<(&str, &str)> = vars.iter().map(|(k, v)| (*k, v.as_str())).collect();
            shard_of(&vars, shards)
        };
        // --array=1-9:2 → ids 1, 3, 5, 7, 9.
        assert_eq!(of("1", None), Ok(Some(Shard { index: 0, count: 5 })));
        assert_eq!(of("9", Some(5)), Ok(Some(Shard { index: 4, count: 5 })));
        assert!(of("4", None).unwrap_err().contains("not MIN + k·STEP"));
        assert!(
            of("11", None)
                .unwrap_err()
                .contains("index 5 is not below the count 5")
        );
        assert!(
            of("0", None)
                .unwrap_err()
                .contains("SLURM_ARRAY_TASK_ID: 0")
        );
        assert!(of("3", Some(4)).unwrap_err().contains("--shards says 4"));
        assert!(
            of("x", None)
                .unwrap_err()
                .contains("'x' is not a whole number")
        );
        let no_count = shard_of(&[("SLURM_ARRAY_TASK_ID", "2")], None).unwrap_err();
        assert!(no_count.contains("SLURM_ARRAY_TASK_COUNT: is not set"));
    }

    #[test]
    fn kubernetes_indexed_jobs_need_the_shard_count() {
        let job = [("JOB_COMPLETION_INDEX", "3")];
        assert_eq!(
            shard_of(&job, Some(4)),
            Ok(Some(Shard { index: 3, count: 4 }))
        );
        assert!(shard_of(&job, None).unwrap_err().contains("--shards n"));
        assert!(
            shard_of(&job, Some(3))
                .unwrap_err()
                .contains("with --shards 3")
        );
        assert_eq!(shard_of(&[], None), Ok(None));
        assert!(shard_of(&[], Some(4)).unwrap_err().contains("neither"));
    }
}
