//! PNG line plots with `plotters` (bitmap backend, `ab_glyph` text rendering).
//!
//! Text uses DejaVu Sans embedded from the `dejavu` crate and registered with plotters once, so
//! plotting needs no system fonts or -dev libraries. The bitmap is encoded with the pure-Rust
//! `png` crate.

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::FontStyle;
use thiserror::Error;

/// Errors of the plot writers.
#[derive(Debug, Error)]
pub enum PlotError {
    /// The embedded font could not be registered.
    #[error("font registration failed")]
    Font,
    /// No finite data point in any series.
    #[error("nothing to plot: no finite data points")]
    NoData,
    /// A drawing error from plotters.
    #[error("drawing: {0}")]
    Draw(String),
    /// PNG encoding error.
    #[error("PNG encoding: {0}")]
    Png(#[from] png::EncodingError),
    /// File error.
    #[error("writing {path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesStyle {
    /// Connected line.
    Line,
    /// Unconnected circle markers.
    Markers,
}

/// One named data series.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Legend label.
    pub name: &'a str,
    /// (x, y) points; non-finite points are skipped.
    pub points: &'a [(f64, f64)],
    /// Line or markers.
    pub style: SeriesStyle,
}

/// Image size of [`line_plot`] [px].
pub const PLOT_SIZE: (u32, u32) = (960, 640);

/// The family name the embedded font is registered under.
pub(crate) const FONT: &str = "sans-serif";

/// Register the embedded font with plotters (once; every plot calls it first).
pub(crate) fn register_font() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// A plotters drawing error as a [`PlotError`].
pub(crate) fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// Draw the series as a PNG line plot with title, axis labels and legend at `path`.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), PlotError> {
    register_font()?;
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for s in series {
        for p in s.points.iter().filter(finite) {
            x0 = x0.min(p.0);
            x1 = x1.max(p.0);
            y0 = y0.min(p.1);
            y1 = y1.max(p.1);
        }
    }
    if !x0.is_finite() {
        return Err(PlotError::NoData);
    }
    let pad = |a: f64, b: f64| {
        let w = if b > a { b - a } else { a.abs().max(1.0) };
        (a - 0.05 * w, b + 0.05 * w)
    };
    let (x0, x1) = pad(x0, x1);
    let (y0, y1) = pad(y0, y1);
    let (w, h) = PLOT_SIZE;
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 26))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()
            .map_err(draw_err)?;
        for (i, s) in series.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            let pts: Vec<(f64, f64)> = s.points.iter().filter(finite).copied().collect();
            match s.style {
                SeriesStyle::Line => {
                    chart
                        .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                        .map_err(draw_err)?
                        .label(s.name)
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                        });
                }
                SeriesStyle::Markers => {
                    chart
                        .draw_series(pts.into_iter().map(|p| Circle::new(p, 4, color.filled())))
                        .map_err(draw_err)?
                        .label(s.name)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
                }
            }
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(draw_err)?;
        root.present().map_err(draw_err)?;
    }
    write_png(path, &buf, w, h)
}

/// Encode the RGB buffer `rgb` of `w` × `h` pixels as the PNG at `path`.
pub(crate) fn write_png(path: &Path, rgb: &[u8], w: u32, h: u32) -> Result<(), PlotError> {
    let io = |source| PlotError::Io {
        path: path.display().to_string(),
        source,
    };
    let file = super::run_dir::create_file(path).map_err(io)?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(())
}

/// Band colours of [`bands_plot`]: alternating dark and light, as the source's figures.
const BAND_COLOURS: [RGBColor; 4] = [
    RGBColor(30, 60, 150),
    RGBColor(235, 200, 60),
    RGBColor(170, 40, 40),
    RGBColor(120, 190, 120),
];

/// Narrowest picture of [`bands_plot`] and [`field_plot`] (room for the title) [px].
const MIN_WIDTH: u32 = 420;

/// The picture size of a plane view of the rectangle `x` × `z` [m] at `s` pixels per
/// metre: the drawing with a 20 px margin at the sides and 50 px for the title above.
fn frame_size(x: (f64, f64), z: (f64, f64), s: f64) -> (u32, u32) {
    let (pw, ph) = (
        ((x.1 - x.0) * s).ceil() as u32,
        ((z.1 - z.0) * s).ceil() as u32,
    );
    ((pw + 40).max(MIN_WIDTH), ph + 70)
}

/// The pixel of the point (x, z) [m] in a [`frame_size`] picture.
fn to_pixel(x: (f64, f64), z: (f64, f64), s: f64) -> impl Fn(f64, f64) -> (i32, i32) {
    move |xx, zz| {
        (
            20 + ((xx - x.0) * s).round() as i32,
            50 + ((z.1 - zz) * s).round() as i32,
        )
    }
}

/// Pixels per metre of a plot of the `span` × `height` [m] rectangle at most `max` pixels
/// tall and `max_w` wide.
fn scale_to(span: f64, height: f64, max_w: u32, max_h: u32) -> f64 {
    (max_h as f64 / height).min(max_w as f64 / span)
}

/// The particles of a plane assembly as discs coloured by band: `discs` = (x, z, radius,
/// band) [m], in the rectangle `x` × `z` [m] (walls drawn as its border).
pub fn bands_plot(
    path: &Path,
    title: &str,
    discs: &[(f64, f64, f64, u32)],
    x: (f64, f64),
    z: (f64, f64),
) -> Result<(), PlotError> {
    register_font()?;
    if discs.is_empty() {
        return Err(PlotError::NoData);
    }
    let s = scale_to(x.1 - x.0, z.1 - z.0, 600, 1800);
    let (w, h) = frame_size(x, z, s);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        root.draw_text(title, &(FONT, 18).into_text_style(&root), (10, 8))
            .map_err(draw_err)?;
        let px = to_pixel(x, z, s);
        for &(cx, cz, r, band) in discs {
            let c = BAND_COLOURS[band as usize % BAND_COLOURS.len()];
            let rad = ((r * s).round() as u32).max(1);
            root.draw(&Circle::new(px(cx, cz), rad, c.filled()))
                .map_err(draw_err)?;
        }
        root.draw(&Rectangle::new(
            [px(x.0, z.1), px(x.1, z.0)],
            BLACK.stroke_width(2),
        ))
        .map_err(draw_err)?;
        root.present().map_err(draw_err)?;
    }
    write_png(path, &buf, w, h)
}

/// A cell field of a plane mesh as coloured cells with iso-lines (the equipotentials of
/// a pressure field): `values[i + nx·k]` on `nx` × `nz` cells of the rectangle `x` × `z`
/// [m]; `levels` iso-lines at equal steps between the extremes, found along each column
/// by linear interpolation between cell centres and joined across the columns.
pub fn field_plot(
    path: &Path,
    title: &str,
    values: &[f64],
    (nx, nz): (usize, usize),
    x: (f64, f64),
    z: (f64, f64),
    levels: usize,
) -> Result<(), PlotError> {
    register_font()?;
    if values.len() != nx * nz || nx == 0 || nz == 0 || values.iter().any(|v| !v.is_finite()) {
        return Err(PlotError::NoData);
    }
    let lo = values.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let s = scale_to(x.1 - x.0, z.1 - z.0, 600, 1200);
    let (w, h) = frame_size(x, z, s);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        root.draw_text(title, &(FONT, 16).into_text_style(&root), (10, 8))
            .map_err(draw_err)?;
        let px = to_pixel(x, z, s);
        let (dx, dz) = ((x.1 - x.0) / nx as f64, (z.1 - z.0) / nz as f64);
        for k in 0..nz {
            for i in 0..nx {
                let t = if hi > lo {
                    (values[i + nx * k] - lo) / (hi - lo)
                } else {
                    0.5
                };
                let c = RGBColor(
                    (60.0 + 195.0 * t) as u8,
                    (90.0 + 120.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8,
                    (255.0 - 195.0 * t) as u8,
                );
                let (x0, z0) = (x.0 + i as f64 * dx, z.0 + k as f64 * dz);
                // One pixel over into the next cell: no gap where the edges round apart.
                let (a, b) = (px(x0, z0 + dz), px(x0 + dx, z0));
                root.draw(&Rectangle::new([a, (b.0 + 1, b.1 + 1)], c.filled()))
                    .map_err(draw_err)?;
            }
        }
        if hi > lo {
            for l in 1..=levels {
                let level = lo + (hi - lo) * l as f64 / (levels + 1) as f64;
                let mut line: Vec<(i32, i32)> = Vec::new();
                for i in 0..nx {
                    let xc = x.0 + (i as f64 + 0.5) * dx;
                    let crossing = (0..nz.saturating_sub(1)).find_map(|k| {
                        let (a, b) = (values[i + nx * k], values[i + nx * (k + 1)]);
                        ((a - level) * (b - level) <= 0.0 && a != b)
                            .then(|| z.0 + (k as f64 + 0.5 + (level - a) / (b - a)) * dz)
                    });
                    match crossing {
                        Some(zc) => line.push(px(xc, zc)),
                        None => {
                            if line.len() > 1 {
                                root.draw(&PathElement::new(line.clone(), BLACK.stroke_width(2)))
                                    .map_err(draw_err)?;
                            }
                            line.clear();
                        }
                    }
                }
                if line.len() > 1 {
                    root.draw(&PathElement::new(line, BLACK.stroke_width(2)))
                        .map_err(draw_err)?;
                }
            }
        }
        root.draw(&Rectangle::new(
            [px(x.0, z.1), px(x.1, z.0)],
            BLACK.stroke_width(2),
        ))
        .map_err(draw_err)?;
        root.present().map_err(draw_err)?;
    }
    write_png(path, &buf, w, h)
}
