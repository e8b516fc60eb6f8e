//! `sweep --search`: the source's binary search for the transition of a 0/1 outcome (SPEC
//! §4.6): from a value where the outcome is surely 0 (`lo`) and one where it is surely 1
//! (`hi`), try the midpoint with N runs; at least K outcomes 1 (the source: 5 of 6) make it
//! the new `hi`, fewer the new `lo` ("every value with fewer than 5 stable runs became the
//! new lower bound"); repeat `steps` times. The two end values are run too, so that the
//! fit sees them.

/// One value of the search and what it gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    pub value: f64,
    /// Outcomes 1 among the runs at the value.
    pub ones: usize,
    pub runs: usize,
}

/// The probes of a search from `lo` to `hi` with `steps` bisections, `k` outcomes 1 out of
/// the runs of a value making it an upper bound; `eval(value)` runs the value and returns
/// (outcomes 1, runs with an outcome). Ends early when `eval` returns `None` (a signal).
pub fn bisect(
    lo: f64,
    hi: f64,
    steps: usize,
    k: usize,
    mut eval: impl FnMut(f64) -> Option<(usize, usize)>,
) -> Vec<Probe> {
    let mut probes = Vec::new();
    for v in [lo, hi] {
        let Some((ones, runs)) = eval(v) else {
            return probes;
        };
        probes.push(Probe {
            value: v,
            ones,
            runs,
        });
    }
    let (mut lo, mut hi) = (lo, hi);
    for _ in 0..steps {
        let mid = 0.5 * (lo + hi);
        let Some((ones, runs)) = eval(mid) else {
            break;
        };
        probes.push(Probe {
            value: mid,
            ones,
            runs,
        });
        if ones >= k {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    probes
}

/// The bracket [lo, hi] the probes leave (the last value below and above, by the rule).
pub fn bracket(probes: &[Probe], k: usize) -> Option<(f64, f64)> {
    let (first, second) = (probes.first()?, probes.get(1)?);
    let (mut lo, mut hi) = (first.value, second.value);
    for p in &probes[2..] {
        if p.ones >= k {
            hi = p.value;
        } else {
            lo = p.value;
        }
    }
    Some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_5_2_is_the_recorded_search() {
        // SPEC §4.6 Table 5.2: the stable runs of 6 at each value the source tried.
        let table = [
            (0.2, 0),
            (0.5, 6),
            (0.35, 0),
            (0.425, 3),
            (0.4625, 6),
            (0.44375, 4),
            (0.453125, 4),
        ];
        let probes = bisect(0.2, 0.5, 5, 5, |v| {
            table
                .iter()
                .find(|(x, _)| (x - v).abs() < 1e-12)
                .map(|&(_, ones)| (ones, 6))
        });
        let visited: Vec<f64> = probes.iter().map(|p| p.value).collect();
        let want: Vec<f64> = table.iter().map(|t| t.0).collect();
        assert_eq!(visited, want);
        assert_eq!(bracket(&probes, 5), Some((0.453125, 0.4625)));
    }

    #[test]
    fn a_stop_ends_the_search() {
        let mut n = 0;
        let probes = bisect(0.0, 1.0, 10, 1, |v| {
            n += 1;
            (n <= 3).then_some((usize::from(v > 0.3), 1))
        });
        assert_eq!(probes.len(), 3);
        assert_eq!(bracket(&probes, 1), Some((0.0, 0.5)));
    }
}
