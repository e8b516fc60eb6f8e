//! `DIR/fit.png` of a sweep with `--fit`: the fitted probability of outcome 1 against the
//! swept key ([`crate::stats::logistic`]), the observed 0/1 outcomes of every run, the
//! observed fraction at each value, and the x at p = 0.5 and p = 0.95 (the d_50 and d_95 of
//! the sinkhole ensembles, SPEC §4.6, when the key is d_m/d_throat).

use std::path::Path;

use crate::output::plot::{line_plot, PlotError, Series, SeriesStyle};
use crate::stats::logistic::LogisticFit;

/// Points of the fitted curve.
const CURVE_POINTS: usize = 200;

/// Draw the fit of outcomes `y` at values `x` (`key` the swept case key, `result` the
/// fitted result) as the PNG at `path`.
pub fn plot_fit(
    path: &Path,
    key: &str,
    result: &str,
    x: &[f64],
    y: &[bool],
    model: &LogisticFit,
) -> Result<(), PlotError> {
    let (lo, hi) = x
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return Err(PlotError::NoData);
    }
    let span = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
    let (a, b) = (lo - 0.1 * span, hi + 0.1 * span);
    let curve: Vec<(f64, f64)> = (0..=CURVE_POINTS)
        .map(|k| {
            let v = a + (b - a) * k as f64 / CURVE_POINTS as f64;
            (v, model.probability(v))
        })
        .collect();
    let observed: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .map(|(&v, &o)| (v, if o { 1.0 } else { 0.0 }))
        .collect();
    // The observed fraction at each distinct value.
    let mut values: Vec<f64> = x.to_vec();
    values.sort_by(f64::total_cmp);
    values.dedup();
    let fraction: Vec<(f64, f64)> = values
        .iter()
        .map(|&v| {
            let at: Vec<bool> = x
                .iter()
                .zip(y)
                .filter(|(w, _)| **w == v)
                .map(|(_, o)| *o)
                .collect();
            let ones = at.iter().filter(|o| **o).count();
            (v, ones as f64 / at.len() as f64)
        })
        .collect();
    let vertical = |p: f64| {
        let xp = model.inverse_prediction(p, 0.95).x;
        vec![(xp, 0.0), (xp, p)]
    };
    let (x50, x95) = (vertical(0.5), vertical(0.95));
    let name50 = format!("x at p = 0.5: {:.4}", x50[0].0);
    let name95 = format!("x at p = 0.95: {:.4}", x95[0].0);
    let series = [
        Series {
            name: "fitted P(outcome 1)",
            points: &curve,
            style: SeriesStyle::Line,
        },
        Series {
            name: "runs (0 or 1)",
            points: &observed,
            style: SeriesStyle::Markers,
        },
        Series {
            name: "observed fraction",
            points: &fraction,
            style: SeriesStyle::Markers,
        },
        Series {
            name: &name50,
            points: &x50,
            style: SeriesStyle::Line,
        },
        Series {
            name: &name95,
            points: &x95,
            style: SeriesStyle::Line,
        },
    ];
    line_plot(
        path,
        &format!(
            "{result} against {key}: logistic fit, {} runs (b0 = {:.3}, b1 = {:.3})",
            x.len(),
            model.b0,
            model.b1
        ),
        key,
        &format!("P({result} = 1)"),
        &series,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::logistic::fit;

    /// The source's Table 5.2 (70° funnel) drawn: a PNG of the plot size whose pixels hold
    /// the curve's colour (not a blank image).
    #[test]
    fn table_5_2_is_drawn() {
        let rows: [(f64, [u8; 6]); 4] = [
            (0.35, [0, 0, 0, 0, 0, 0]),
            (0.425, [1, 1, 0, 0, 1, 0]),
            (0.44375, [1, 0, 1, 0, 1, 1]),
            (0.4625, [1, 1, 1, 1, 1, 1]),
        ];
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for (d, runs) in rows {
            for r in runs {
                x.push(d);
                y.push(r == 1);
            }
        }
        let m = fit(&x, &y).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fit.png");
        plot_fit(&path, "d_m/d_throat", "stable", &x, &y, &m).unwrap();
        let decoder = png::Decoder::new(std::fs::File::open(&path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(
            (info.width, info.height),
            crate::output::plot::PLOT_SIZE,
            "{info:?}"
        );
        let distinct: std::collections::HashSet<&[u8]> = buf.chunks(3).collect();
        assert!(distinct.len() > 20, "{} colours", distinct.len());
        // Nothing to draw is an error, not an empty image.
        assert!(matches!(
            plot_fit(&path, "k", "r", &[], &[], &m),
            Err(PlotError::NoData)
        ));
    }
}
