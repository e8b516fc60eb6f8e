//! The plots of the verification: lines held as owned points, drawn with
//! `output::plot::line_plot`.

use std::path::Path;

use anyhow::{Context, Result};

use crate::output::plot::{line_plot, Series, SeriesStyle};

/// A line to plot: label, points (x, y), style.
pub type PlotLine = (String, Vec<(f64, f64)>, SeriesStyle);

/// Draw `lines` into the PNG at `path` with axis labels `x` and `y`.
pub fn plot_lines(path: &Path, title: &str, x: &str, y: &str, lines: &[PlotLine]) -> Result<()> {
    let s: Vec<Series> = lines
        .iter()
        .map(|(name, pts, style)| Series {
            name,
            points: pts,
            style: *style,
        })
        .collect();
    line_plot(path, title, x, y, &s).with_context(|| format!("cannot write {}", path.display()))
}
