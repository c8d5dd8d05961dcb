//! `bench --shard`: `K/N` given by hand, or `auto`, read from the job
//! scheduler that started the process: a Slurm job array or a Kubernetes
//! indexed Job.
//!
//! Slurm (`sbatch --array=A-B[:S]`) sets `SLURM_ARRAY_TASK_ID` with
//! `SLURM_ARRAY_TASK_MIN`, `SLURM_ARRAY_TASK_MAX`, `SLURM_ARRAY_TASK_STEP`
//! and `SLURM_ARRAY_TASK_COUNT`; shard K is the task's place in the range.
//! A Kubernetes indexed Job (`completionMode: Indexed`) sets
//! `JOB_COMPLETION_INDEX` (0-based) but not the number of completions, so
//! that comes from `--shard-count N` or the variable `QUADPLAN_SHARD_COUNT`.

use std::collections::BTreeMap;

/// The variables [`from_env`] reads.
pub const VARIABLES: [&str; 7] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_STEP",
    "JOB_COMPLETION_INDEX",
    "QUADPLAN_SHARD_COUNT",
];

/// The scheduler variables of this process.
pub fn process_env() -> BTreeMap<String, String> {
    VARIABLES
        .iter()
        .filter_map(|k| std::env::var(k).ok().map(|v| (k.to_string(), v)))
        .collect()
}

/// Parses `K/N` (1-based K).
pub fn parse(text: &str) -> Result<(usize, usize), String> {
    let (k, n) = text
        .split_once('/')
        .ok_or_else(|| format!("--shard {text:?}: expected K/N (e.g. 2/8) or auto"))?;
    let (k, n): (usize, usize) = (
        k.trim()
            .parse()
            .map_err(|_| format!("--shard {text:?}: K is not a whole number"))?,
        n.trim()
            .parse()
            .map_err(|_| format!("--shard {text:?}: N is not a whole number"))?,
    );
    if n == 0 || k == 0 || k > n {
        return Err(format!("--shard {text:?}: need 1 <= K <= N"));
    }
    Ok((k, n))
}

fn int(vars: &BTreeMap<String, String>, name: &str) -> Result<Option<i64>, String> {
    match vars.get(name) {
        None => Ok(None),
        Some(v) => v
            .trim()
            .parse::<i64>()
            .map(Some)
            .map_err(|_| format!("--shard auto: {name}={v:?} is not a whole number")),
    }
}

/// The shard `(K, N)` (1-based K) that `vars` (scheduler variables, e.g.
/// [`process_env`]) give, `count` being `--shard-count` if given.
pub fn from_env(
    vars: &BTreeMap<String, String>,
    count: Option<usize>,
) -> Result<(usize, usize), String> {
    let slurm = vars.contains_key("SLURM_ARRAY_TASK_ID");
    let k8s = vars.contains_key("JOB_COMPLETION_INDEX");
    let shard = match (slurm, k8s) {
        (true, true) => {
            return Err(
                "--shard auto: both SLURM_ARRAY_TASK_ID and JOB_COMPLETION_INDEX are set; \
                 give --shard K/N to say which"
                    .into(),
            );
        }
        (true, false) => slurm_shard(vars)?,
        (false, true) => k8s_shard(vars, count)?,
        (false, false) => {
            let hint = if vars.keys().any(|k| k.starts_with("SLURM_ARRAY_TASK_")) {
                " (SLURM_ARRAY_TASK_ID is missing)"
            } else {
                ""
            };
            return Err(format!(
                "--shard auto: no job scheduler found{hint}: run it as a Slurm job array \
                 (sbatch --array=0-N, which sets SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT) \
                 or a Kubernetes indexed Job (JOB_COMPLETION_INDEX, with --shard-count N or \
                 QUADPLAN_SHARD_COUNT=N), or give --shard K/N"
            ));
        }
    };
    if slurm && let Some(c) = count.filter(|&c| c != shard.1) {
        return Err(format!(
            "--shard auto: --shard-count {c} differs from the Slurm array's {} tasks",
            shard.1
        ));
    }
    Ok(shard)
}

fn slurm_shard(vars: &BTreeMap<String, String>) -> Result<(usize, usize), String> {
    let id = int(vars, "SLURM_ARRAY_TASK_ID")?.expect("checked by the caller");
    let count = int(vars, "SLURM_ARRAY_TASK_COUNT")?;
    let min = int(vars, "SLURM_ARRAY_TASK_MIN")?;
    let max = int(vars, "SLURM_ARRAY_TASK_MAX")?;
    let step = int(vars, "SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
    if step < 1 {
        return Err(format!(
            "--shard auto: SLURM_ARRAY_TASK_STEP={step} must be at least 1"
        ));
    }
    let (k, n) = match (min, max, count) {
        (Some(min), Some(max), count) => {
            if min > max {
                return Err(format!(
                    "--shard auto: SLURM_ARRAY_TASK_MIN={min} is above SLURM_ARRAY_TASK_MAX={max}"
                ));
            }
            if id < min || id > max || (id - min) % step != 0 {
                return Err(format!(
                    "--shard auto: SLURM_ARRAY_TASK_ID={id} is not in the array {min}-{max}:{step}"
                ));
            }
            let n = (max - min) / step + 1;
            if let Some(c) = count
                && c != n
            {
                return Err(format!(
                    "--shard auto: SLURM_ARRAY_TASK_COUNT={c}, but {min}-{max}:{step} is {n} tasks; \
                     an array with gaps (e.g. --array=1,4,9) cannot be split evenly: use a range \
                     such as --array=0-{}",
                    c - 1
                ));
            }
            ((id - min) / step + 1, n)
        }
        (None, None, Some(c)) => {
            if c < 1 {
                return Err(format!(
                    "--shard auto: SLURM_ARRAY_TASK_COUNT={c} must be at least 1"
                ));
            }
            // Without the range, the array is taken to be 0..COUNT-1.
            if !(0..c).contains(&id) {
                return Err(format!(
                    "--shard auto: SLURM_ARRAY_TASK_ID={id} is not in 0-{} (SLURM_ARRAY_TASK_COUNT={c}); \
                     without SLURM_ARRAY_TASK_MIN and _MAX the array must be --array=0-{}",
                    c - 1,
                    c - 1
                ));
            }
            (id + 1, c)
        }
        _ => {
            return Err(
                "--shard auto: SLURM_ARRAY_TASK_ID needs SLURM_ARRAY_TASK_COUNT or both \
                 SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_MAX"
                    .into(),
            );
        }
    };
    Ok((k as usize, n as usize))
}

fn k8s_shard(
    vars: &BTreeMap<String, String>,
    count: Option<usize>,
) -> Result<(usize, usize), String> {
    let index = int(vars, "JOB_COMPLETION_INDEX")?.expect("checked by the caller");
    let env_count = int(vars, "QUADPLAN_SHARD_COUNT")?;
    let n = match (count, env_count) {
        (Some(c), Some(e)) if c as i64 != e => {
            return Err(format!(
                "--shard auto: --shard-count {c} differs from QUADPLAN_SHARD_COUNT={e}"
            ));
        }
        (Some(c), _) => c as i64,
        (None, Some(e)) => e,
        (None, None) => {
            return Err(format!(
                "--shard auto: JOB_COMPLETION_INDEX={index} is set, but not the number of \
                 completions: give --shard-count N or QUADPLAN_SHARD_COUNT=N (the Job's \
                 spec.completions)"
            ));
        }
    };
    if n < 1 {
        return Err(format!(
            "--shard auto: the shard count {n} must be at least 1"
        ));
    }
    if !(0..n).contains(&index) {
        return Err(format!(
            "--shard auto: JOB_COMPLETION_INDEX={index} is not in 0-{} (shard count {n})",
            n - 1
        ));
    }
    Ok((index as usize + 1, n as usize))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> BTreeMap<String, String> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    #[test]
    fn slurm_arrays_give_the_task_place_in_the_range() {
        let full = |id: &str, min: &str, max: &str, step: &str, count: &str| {
            env(&[
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", min),
                ("SLURM_ARRAY_TASK_MAX", max),
                ("SLURM_ARRAY_TASK_STEP", step),
                ("SLURM_ARRAY_TASK_COUNT", count),
            ])
        };
        // --array=0-7
        assert_eq!(from_env(&full("0", "0", "7", "1", "8"), None), Ok((1, 8)));
        assert_eq!(from_env(&full("7", "0", "7", "1", "8"), None), Ok((8, 8)));
        // --array=1-4
        assert_eq!(from_env(&full("3", "1", "4", "1", "4"), None), Ok((3, 4)));
        // --array=10-20:5
        assert_eq!(
            from_env(&full("15", "10", "20", "5", "3"), None),
            Ok((2, 3))
        );
        // Only the id and the count: the array is 0..count-1.
        let v = env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "5"),
        ]);
        assert_eq!(from_env(&v, None), Ok((3, 5)));
        // Only min and max.
        let v = env(&[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "5"),
            ("SLURM_ARRAY_TASK_MAX", "6"),
        ]);
        assert_eq!(from_env(&v, None), Ok((1, 2)));
        // A matching --shard-count is accepted.
        assert_eq!(from_env(&v, Some(2)), Ok((1, 2)));
    }

    #[test]
    fn inconsistent_slurm_variables_are_refused_with_the_reason() {
        // Variables, --shard-count, what the error says.
        type Case = (
            Vec<(&'static str, &'static str)>,
            Option<usize>,
            &'static str,
        );
        let cases: Vec<Case> = vec![
            (
                vec![("SLURM_ARRAY_TASK_ID", "3")],
                None,
                "needs SLURM_ARRAY_TASK_COUNT",
            ),
            (
                vec![
                    ("SLURM_ARRAY_TASK_ID", "x"),
                    ("SLURM_ARRAY_TASK_COUNT", "2"),
                ],
                None,
                "SLURM_ARRAY_TASK_ID=\"x\" is not a whole number",
            ),
            (
                vec![
                    ("SLURM_ARRAY_TASK_ID", "4"),
                    ("SLURM_ARRAY_TASK_COUNT", "4"),
                ],
                None,
                "must be --array=0-3",
            ),
            (
                vec![
                    ("SLURM_ARRAY_TASK_ID", "9"),
                    ("SLURM_ARRAY_TASK_MIN", "1"),
                    ("SLURM_ARRAY_TASK_MAX", "9"),
                    ("SLURM_ARRAY_TASK_COUNT", "3"),
                ],
                None,
                "an array with gaps",
            ),
            (
                vec![
                    ("SLURM_ARRAY_TASK_ID", "0"),
                    ("SLURM_ARRAY_TASK_MIN", "1"),
                    ("SLURM_ARRAY_TASK_MAX", "4"),
                ],
                None,
                "is not in the array 1-4:1",
            ),
            (
                vec![
                    ("SLURM_ARRAY_TASK_ID", "3"),
                    ("SLURM_ARRAY_TASK_MIN", "0"),
                    ("SLURM_ARRAY_TASK_MAX", "4"),
                    ("SLURM_ARRAY_TASK_STEP", "2"),
                ],
                None,
                "is not in the array 0-4:2",
            ),
            (
                vec![
                    ("SLURM_ARRAY_TASK_ID", "0"),
                    ("SLURM_ARRAY_TASK_COUNT", "2"),
                ],
                Some(3),
                "--shard-count 3 differs from the Slurm array's 2 tasks",
            ),
            (
                vec![("SLURM_ARRAY_TASK_COUNT", "2")],
                None,
                "no job scheduler found (SLURM_ARRAY_TASK_ID is missing)",
            ),
            (
                vec![("SLURM_ARRAY_TASK_ID", "0"), ("JOB_COMPLETION_INDEX", "0")],
                Some(2),
                "both SLURM_ARRAY_TASK_ID and JOB_COMPLETION_INDEX",
            ),
        ];
        for (pairs, count, expected) in cases {
            let err = from_env(&env(&pairs), count).unwrap_err();
            assert!(err.contains(expected), "{pairs:?}: {err}");
        }
    }

    #[test]
    fn kubernetes_indexed_jobs_need_the_completions_count() {
        let v = env(&[("JOB_COMPLETION_INDEX", "0")]);
        assert_eq!(from_env(&v, Some(4)), Ok((1, 4)));
        let v = env(&[("JOB_COMPLETION_INDEX", "3"), ("QUADPLAN_SHARD_COUNT", "4")]);
        assert_eq!(from_env(&v, None), Ok((4, 4)));
        assert_eq!(from_env(&v, Some(4)), Ok((4, 4)));
        let err = from_env(&v, Some(5)).unwrap_err();
        assert!(
            err.contains("--shard-count 5 differs from QUADPLAN_SHARD_COUNT=4"),
            "{err}"
        );
        let err = from_env(&env(&[("JOB_COMPLETION_INDEX", "1")]), None).unwrap_err();
        assert!(
            err.contains("give --shard-count N or QUADPLAN_SHARD_COUNT=N"),
            "{err}"
        );
        let err = from_env(&env(&[("JOB_COMPLETION_INDEX", "4")]), Some(4)).unwrap_err();
        assert!(
            err.contains("JOB_COMPLETION_INDEX=4 is not in 0-3 (shard count 4)"),
            "{err}"
        );
        let err = from_env(&env(&[("JOB_COMPLETION_INDEX", "-1")]), Some(4)).unwrap_err();
        assert!(
            err.contains("JOB_COMPLETION_INDEX=-1 is not in 0-3"),
            "{err}"
        );
    }

    #[test]
    fn no_scheduler_says_what_to_set() {
        let err = from_env(&BTreeMap::new(), None).unwrap_err();
        assert!(err.contains("no job scheduler found"), "{err}");
        assert!(err.contains("SLURM_ARRAY_TASK_ID") && err.contains("JOB_COMPLETION_INDEX"));
    }

    #[test]
    fn k_of_n_by_hand() {
        assert_eq!(parse("2/8"), Ok((2, 8)));
        assert!(parse("0/8").is_err());
        assert!(parse("9/8").is_err());
        assert!(parse("auto").unwrap_err().contains("or auto"));
    }
}
