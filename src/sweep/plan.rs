//! The runs of a sweep: the values of the swept case key and the repeats of each, with
//! their seeds and folders.

use std::path::{Path, PathBuf};

/// Most runs one sweep may plan.
pub const MAX_RUNS: usize = 100_000;

/// `--param KEY=START:STOP:STEP`: the values START, START + STEP, … up to STOP (STOP
/// included when the steps reach it to 1e-9 of STEP).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Param {
    pub key: String,
    pub values: Vec<f64>,
}

impl Param {
    pub fn parse(text: &str) -> Result<Param, String> {
        let bad = |why: &str| format!("--param `{text}`: {why} (give KEY=START:STOP:STEP)");
        let (key, range) = text.split_once('=').ok_or_else(|| bad("no `=`"))?;
        let key = key.trim();
        if key.is_empty() {
            return Err(bad("no key"));
        }
        let parts: Vec<&str> = range.split(':').collect();
        let [start, stop, step] = parts[..] else {
            return Err(bad("the range needs three numbers"));
        };
        let num = |s: &str, what: &str| -> Result<f64, String> {
            let v: f64 = s
                .trim()
                .parse()
                .map_err(|_| bad(&format!("{what} `{s}` is not a number")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(&format!("{what} must be finite")))
            }
        };
        let (start, stop, step) = (num(start, "START")?, num(stop, "STOP")?, num(step, "STEP")?);
        if !(step > 0.0) {
            return Err(bad("STEP must be positive"));
        }
        if stop < start {
            return Err(bad("STOP must not be below START"));
        }
        let count = ((stop - start) / step + 1e-9).floor() + 1.0;
        if count > MAX_RUNS as f64 {
            return Err(bad(&format!("{count} values, more than {MAX_RUNS}")));
        }
        // To 12 significant digits: 0.018, not 0.018000000000000002.
        let values = (0..count as usize)
            .map(|k| {
                let v = start + k as f64 * step;
                format!("{v:.11e}").parse().unwrap_or(v)
            })
            .collect();
        Ok(Param {
            key: key.to_string(),
            values,
        })
    }
}

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedRun {
    /// Index in the sweep (the row of `runs.csv`).
    pub index: usize,
    /// The swept key's value.
    pub value: f64,
    /// Repeat number at this value (0-based).
    pub repeat: usize,
    /// The seed given to `--seed-key` (`value index · repeats + repeat + 1`: every run of the
    /// sweep draws its own assembly).
    pub seed: u64,
    /// Its run folder.
    pub dir: PathBuf,
}

/// Every run of `param` × `repeats` under `out/runs/`.
pub fn plan(param: &Param, repeats: usize, out: &Path) -> Result<Vec<PlannedRun>, String> {
    if repeats == 0 {
        return Err("--repeats must be at least 1".into());
    }
    let total = param.values.len().saturating_mul(repeats);
    if total > MAX_RUNS {
        return Err(format!(
            "{} values × {repeats} repeats = {total} runs, more than {MAX_RUNS}",
            param.values.len()
        ));
    }
    let mut runs = Vec::with_capacity(total);
    for (i, &value) in param.values.iter().enumerate() {
        for repeat in 0..repeats {
            let index = runs.len();
            runs.push(PlannedRun {
                index,
                value,
                repeat,
                seed: (i * repeats + repeat + 1) as u64,
                dir: out.join("runs").join(format!("{index:05}")),
            });
        }
    }
    Ok(runs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_their_end_and_refuse_nonsense() {
        let p = Param::parse("inlet.superficial_velocity=0.01:0.02:0.005").unwrap();
        assert_eq!(p.key, "inlet.superficial_velocity");
        assert_eq!(p.values.len(), 3);
        assert_eq!(p.values, vec![0.01, 0.015, 0.02]);
        assert_eq!(Param::parse("a=1:1:1").unwrap().values, vec![1.0]);
        for bad in [
            "a",
            "=1:2:1",
            "a=1:2",
            "a=1:2:0",
            "a=1:2:-1",
            "a=2:1:1",
            "a=x:2:1",
            "a=1:inf:1",
            "a=0:1e9:1e-3",
        ] {
            assert!(Param::parse(bad).is_err(), "{bad} accepted");
        }
    }

    #[test]
    fn every_run_has_its_own_seed_and_folder() {
        let p = Param::parse("k=0:1:0.5").unwrap();
        let runs = plan(&p, 2, Path::new("/s")).unwrap();
        assert_eq!(runs.len(), 6);
        let seeds: std::collections::BTreeSet<u64> = runs.iter().map(|r| r.seed).collect();
        assert_eq!(seeds.len(), 6);
        assert_eq!(runs[5].dir, Path::new("/s/runs/00005"));
        assert!(plan(&p, 0, Path::new("/s")).is_err());
    }
}
