//! The PNGs of a sheet-pile run folder:
//!
//! * `<prefix>pressure.png`: level 0's cell pressures (colour) over the domain with the
//!   pile and the iso-lines p = k p_kb/n_d, k = 1…n_d−1, of the computed field (the
//!   equipotentials of the ideal flow net, SPEC §4.4);
//! * `<prefix>discharge.png`: q against i_e over the levels, the Darcy lines
//!   q = k_p(n) n_f l i_e (Eq. 7.1 with h_L = n_d l i_e, Eq. 7.2) at the mean and the minimum
//!   porosity of level 0, and the exit gradient at which the run went quick;
//! * `<prefix>forces_<k>.png`: particles and the contact-force network (line width ∝ normal
//!   force, normalised by the plot's largest) at the level nearest the reference i_e and at
//!   the last level.
//!
//! Drawn with plotters and the project's embedded font ([`crate::output::plot`]).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::files::{self, Contacts, HeadField, Particles, RunSummary};
use super::{flow_net, reference_values, SheetPileRun};
use crate::output::plot::{draw_err, register_font, write_png, SeriesStyle as Style, FONT};
use crate::verify::plot_lines::{plot_lines, PlotLine};
use crate::verify::reference_files::ReferenceValues;

/// The sheet pile: a vertical segment at x from z_tip up to z_top [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pile {
    pub x: f64,
    pub z_tip: f64,
    pub z_top: f64,
}

impl Pile {
    /// The pile of the run: the first x-normal `parameters.cfd.baffles` entry (its
    /// `position` and the z-range of its face box, clipped to the domain), else
    /// `pile_position_m` and `pile_depth_m` (below the domain top) of `values`.
    pub fn of(summary: &RunSummary, field: &HeadField, values: &ReferenceValues) -> Result<Pile> {
        let (_, _, z0, z1) = field.bounds();
        let baffle = summary
            .get("parameters.cfd.baffles")
            .and_then(|b| b.as_array())
            .and_then(|b| {
                b.iter().find(|b| {
                    b["axis"]
                        .as_str()
                        .is_some_and(|a| a.eq_ignore_ascii_case("x"))
                })
            });
        if let Some(b) = baffle {
            if let (Some(x), Some(lo), Some(hi)) = (
                b["position"].as_f64(),
                b["from"][2].as_f64(),
                b["to"][2].as_f64(),
            ) {
                return Ok(Pile {
                    x,
                    z_tip: lo.min(hi).max(z0),
                    z_top: lo.max(hi).min(z1),
                });
            }
        }
        let depth = values.value("pile_depth_m")?.value;
        Ok(Pile {
            x: values.value("pile_position_m")?.value,
            z_tip: z1 - depth,
            z_top: z1,
        })
    }

    /// Whether the segment from x = a to x = b at heights up to `z` crosses the pile.
    fn blocks(&self, a: f64, b: f64, z_hi: f64) -> bool {
        a.min(b) < self.x && a.max(b) > self.x && z_hi > self.z_tip
    }
}

/// Write all the PNGs of the run folder `dir` into `out` (names start with `prefix`);
/// returns their paths.
pub fn plot_sheet_pile(dir: &Path, out: &Path, prefix: &str) -> Result<Vec<PathBuf>> {
    let values = reference_values()?;
    plot_with(dir, out, prefix, &values)
}

/// [`plot_sheet_pile`] with the reference values `values`.
pub fn plot_with(
    dir: &Path,
    out: &Path,
    prefix: &str,
    values: &ReferenceValues,
) -> Result<Vec<PathBuf>> {
    let run = SheetPileRun::read(dir)?;
    let mut written = Vec::new();
    let path = out.join(format!("{prefix}pressure.png"));
    plot_pressure(dir, &run, values, &path)?;
    written.push(path);
    let path = out.join(format!("{prefix}discharge.png"));
    plot_discharge(&run, values, &path)?;
    written.push(path);
    for k in force_levels(&run, values)? {
        let path = out.join(format!("{prefix}forces_{k}.png"));
        plot_forces(dir, &run, values, k, &path)?;
        written.push(path);
    }
    Ok(written)
}

/// The levels of the force plots: the one whose i_e is nearest `force_plot_exit_gradient`
/// and the last one (once if they coincide).
pub fn force_levels(run: &SheetPileRun, values: &ReferenceValues) -> Result<Vec<usize>> {
    let target = values.value("force_plot_exit_gradient")?.value;
    let levels = &run.curve.levels;
    let near = levels
        .iter()
        .min_by(|a, b| {
            (a.exit_gradient - target)
                .abs()
                .total_cmp(&(b.exit_gradient - target).abs())
        })
        .map(|l| l.level)
        .context("no levels")?;
    let last = levels.len() - 1;
    Ok(if near == last {
        vec![last]
    } else {
        vec![near, last]
    })
}

/// A viridis-like colour of t in [0, 1].
fn colour(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (STOPS.len() - 1) as f64;
    let i = (s.floor() as usize).min(STOPS.len() - 2);
    let w = s - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |u: f64, v: f64| (u + w * (v - u)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The field on the nodes of a grid padded by the domain boundary: zero gradient on the
/// sides and the bottom, the fixed surface pressures on the top (p_up upstream of the
/// pile, 0 downstream). Returns (x nodes, z nodes, values, row length).
fn padded_nodes(field: &HeadField, pile: &Pile, p_up: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (x0, x1, z0, z1) = field.bounds();
    let mut xs = vec![x0];
    xs.extend((0..field.nx).map(|i| field.x[i]));
    xs.push(x1);
    let mut zs = vec![z0];
    zs.extend((0..field.nz).map(|j| field.z[j * field.nx]));
    zs.push(z1);
    let (mx, mz) = (xs.len(), zs.len());
    let mut v = vec![0.0; mx * mz];
    for jj in 0..mz {
        for ii in 0..mx {
            let i = ii.clamp(1, field.nx) - 1;
            v[jj * mx + ii] = if jj == mz - 1 {
                if xs[ii] < pile.x {
                    p_up
                } else {
                    0.0
                }
            } else {
                let j = jj.clamp(1, field.nz) - 1;
                field.p[field.index(i, j)]
            };
        }
    }
    (xs, zs, v)
}

/// Marching squares: the segments of the iso-line `c` of the node values `v` on the grid
/// `xs` × `zs`, leaving out the squares that straddle the pile.
fn iso_segments(
    xs: &[f64],
    zs: &[f64],
    v: &[f64],
    c: f64,
    pile: &Pile,
) -> Vec<((f64, f64), (f64, f64))> {
    let mx = xs.len();
    let mut out = Vec::new();
    let cross = |a: (f64, f64, f64), b: (f64, f64, f64)| -> Option<(f64, f64)> {
        let (da, db) = (a.2 - c, b.2 - c);
        if (da < 0.0) == (db < 0.0) || da == db {
            return None;
        }
        let w = da / (da - db);
        Some((a.0 + w * (b.0 - a.0), a.1 + w * (b.1 - a.1)))
    };
    for j in 0..zs.len() - 1 {
        for i in 0..mx - 1 {
            if pile.blocks(xs[i], xs[i + 1], zs[j + 1]) {
                continue;
            }
            let node = |ii: usize, jj: usize| (xs[ii], zs[jj], v[jj * mx + ii]);
            let (bl, br, tr, tl) = (
                node(i, j),
                node(i + 1, j),
                node(i + 1, j + 1),
                node(i, j + 1),
            );
            let e = [cross(bl, br), cross(br, tr), cross(tr, tl), cross(tl, bl)];
            let pts: Vec<(f64, f64)> = e.iter().flatten().copied().collect();
            match pts.len() {
                2 => out.push((pts[0], pts[1])),
                4 => {
                    let centre = 0.25 * (bl.2 + br.2 + tr.2 + tl.2);
                    let (b, r, t, l) = (pts[0], pts[1], pts[2], pts[3]);
                    if (centre < c) == (bl.2 < c) {
                        out.push((b, r));
                        out.push((t, l));
                    } else {
                        out.push((l, b));
                        out.push((r, t));
                    }
                }
                _ => {}
            }
        }
    }
    out
}

type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Image size for a chart of data aspect `dz/dx` at plot width `w` [px], plus the margins
/// of [`mm_chart`].
fn image_size(w: u32, extra_w: u32, aspect: f64) -> (u32, u32) {
    let h = (w as f64 * aspect).round() as u32;
    (w + 16 * 2 + 70 + extra_w, h + 16 * 2 + 45 + 50)
}

fn mm_chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    title: &str,
    x: (f64, f64),
    z: (f64, f64),
) -> Result<Chart<'a, 'b>> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 22))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x.0 * 1e3..x.1 * 1e3, z.0 * 1e3..z.1 * 1e3)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x [mm]")
        .y_desc("z [mm]")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()
        .map_err(draw_err)?;
    Ok(chart)
}

fn mm(p: (f64, f64)) -> (f64, f64) {
    (p.0 * 1e3, p.1 * 1e3)
}

/// `<prefix>pressure.png`: level 0's pressure field, the pile and the flow-net
/// equipotentials (iso-lines of the computed field).
pub fn plot_pressure(
    dir: &Path,
    run: &SheetPileRun,
    values: &ReferenceValues,
    path: &Path,
) -> Result<()> {
    let file = dir.join(files::field_file(0));
    let field = HeadField::read(&file)?;
    let pile = Pile::of(&run.summary, &field, values)?;
    let net = flow_net(values)?;
    let p_up = run.base().p_upstream;
    let (x0, x1, z0, z1) = field.bounds();
    let (dx, dz) = field.cell_size();
    let (pmin, pmax) = field
        .p
        .iter()
        .filter(|p| p.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    if !pmin.is_finite() {
        anyhow::bail!("{}: column `p` has no finite value", file.display());
    }
    let (pmin, pmax) = (pmin.min(0.0), pmax.max(p_up));
    let span = (pmax - pmin).max(1e-30);
    let bar_w = 130;
    let (w, h) = image_size(900, bar_w, (z1 - z0) / (x1 - x0));
    let mut buf = vec![0u8; (w * h * 3) as usize];
    register_font()?;
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let (left, right) = root.split_horizontally(w - bar_w);
        let title = format!(
            "sheet pile, level 0: excess pressure (p_kb = {p_up:.0} Pa); black: p = k p_kb/{}, k = 1..{}",
            net.n_d,
            net.n_d - 1.0
        );
        let mut chart = mm_chart(&left, &title, (x0, x1), (z0, z1))?;
        chart
            .draw_series((0..field.p.len()).map(|k| {
                let (x, z) = (field.x[k], field.z[k]);
                Rectangle::new(
                    [
                        mm((x - 0.5 * dx, z - 0.5 * dz)),
                        mm((x + 0.5 * dx, z + 0.5 * dz)),
                    ],
                    colour((field.p[k] - pmin) / span).filled(),
                )
            }))
            .map_err(draw_err)?;
        let (xs, zs, v) = padded_nodes(&field, &pile, p_up);
        let n_lines = (net.n_d.round() as usize).max(1);
        for k in 1..n_lines {
            let c = k as f64 * p_up / net.n_d;
            let segs = iso_segments(&xs, &zs, &v, c, &pile);
            chart
                .draw_series(
                    segs.iter().map(|(a, b)| {
                        PathElement::new(vec![mm(*a), mm(*b)], BLACK.stroke_width(2))
                    }),
                )
                .map_err(draw_err)?;
            if let Some((a, b)) = segs
                .iter()
                .min_by(|s, t| (s.0 .1 + s.1 .1).total_cmp(&(t.0 .1 + t.1 .1)))
            {
                let at = mm((0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1)));
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{k}/{}", net.n_d),
                        (at.0, at.1 + 0.6),
                        (FONT, 15).into_font().color(&WHITE),
                    )))
                    .map_err(draw_err)?;
            }
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![mm((pile.x, pile.z_tip)), mm((pile.x, pile.z_top))],
                RGBColor(200, 0, 0).stroke_width(6),
            )))
            .map_err(draw_err)?;
        // The colour bar.
        let mut bar = ChartBuilder::on(&right)
            .margin_top(16 + 45)
            .margin_bottom(16 + 50)
            .margin_left(10)
            .right_y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, pmin..pmax)
            .map_err(draw_err)?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc("p [Pa]")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(draw_err)?;
        let steps = 100;
        bar.draw_series((0..steps).map(|s| {
            let a = pmin + span * s as f64 / steps as f64;
            let b = pmin + span * (s + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], colour((a - pmin) / span).filled())
        }))
        .map_err(draw_err)?;
        root.present().map_err(draw_err)?;
    }
    write_png(path, &buf, w, h).with_context(|| format!("cannot write {}", path.display()))
}

/// `<prefix>discharge.png`: q against i_e with the bracketing Darcy lines.
pub fn plot_discharge(run: &SheetPileRun, values: &ReferenceValues, path: &Path) -> Result<()> {
    let net = flow_net(values)?;
    let base = run.base();
    let levels = &run.curve.levels;
    let computed: Vec<(f64, f64)> = levels
        .iter()
        .map(|l| (l.exit_gradient, l.flow_rate))
        .collect();
    let i_max = levels
        .iter()
        .map(|l| l.exit_gradient)
        .fold(0.0, f64::max)
        .max(1.0)
        * 1.1;
    let l = run.exit_length;
    let darcy = |n: f64| -> Vec<(f64, f64)> {
        let k = run.material.permeability(n);
        (0..=20)
            .map(|s| {
                let i = i_max * s as f64 / 20.0;
                (i, net.discharge_at_exit_gradient(k, l, i))
            })
            .collect()
    };
    let q_max = computed
        .iter()
        .map(|p| p.1)
        .chain(darcy(base.mean_porosity).iter().map(|p| p.1))
        .fold(0.0, f64::max);
    let mut lines: Vec<PlotLine> = vec![
        ("CFD-DEM (levels)".into(), computed.clone(), Style::Markers),
        ("CFD-DEM".into(), computed, Style::Line),
        (
            format!("Darcy, flow net, mean n = {:.3}", base.mean_porosity),
            darcy(base.mean_porosity),
            Style::Line,
        ),
        (
            format!("Darcy, flow net, min n = {:.3}", base.min_porosity),
            darcy(base.min_porosity),
            Style::Line,
        ),
    ];
    if run.went_quick()? {
        if let Some(i) = run.quick_exit_gradient()? {
            lines.push((
                format!("quick at i_e = {i:.3}"),
                vec![(i, 0.0), (i, q_max)],
                Style::Line,
            ));
        }
    }
    plot_lines(
        path,
        &format!(
            "sheet pile: discharge vs exit gradient (q = k n_f l i_e, n_f = {}, l = {:.2} mm)",
            net.n_f,
            l * 1e3
        ),
        "exit gradient i_e [-]",
        "discharge q [m3/s per m]",
        &lines,
    )
}

/// `<prefix>forces_<k>.png`: particles and the contact-force chains of level `k`.
pub fn plot_forces(
    dir: &Path,
    run: &SheetPileRun,
    values: &ReferenceValues,
    k: usize,
    path: &Path,
) -> Result<()> {
    let field = HeadField::read(&dir.join(files::field_file(k)))?;
    let particles = Particles::read(&dir.join(files::particles_file(k)))?;
    let contacts = Contacts::read(&dir.join(files::contacts_file(k)))?;
    let pile = Pile::of(&run.summary, &field, values)?;
    let level = run
        .curve
        .levels
        .get(k)
        .with_context(|| format!("no level {k} in {}", files::CURVE_FILE))?;
    let (mut x0, mut x1, mut z0, mut z1) = field.bounds();
    let ground = z1;
    for ((x, z), r) in particles.x.iter().zip(&particles.z).zip(&particles.radius) {
        x0 = x0.min(x - r);
        x1 = x1.max(x + r);
        z0 = z0.min(z - r);
        z1 = z1.max(z + r);
    }
    let f_max = contacts
        .force
        .iter()
        .filter(|f| f.is_finite())
        .fold(0.0, |a: f64, f| a.max(*f));
    let (w, h) = image_size(1000, 0, (z1 - z0) / (x1 - x0));
    let mut buf = vec![0u8; (w * h * 3) as usize];
    register_font()?;
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let title = format!(
            "sheet pile, level {k}: p_kb = {:.0} Pa, i_e = {:.3}; contact forces, width / max {:.3e} N",
            level.p_upstream, level.exit_gradient, f_max
        );
        let mut chart = mm_chart(&root, &title, (x0, x1), (z0, z1))?;
        let px = |x: f64, z: f64, r: f64| {
            let a = chart.backend_coord(&mm((x, z)));
            let b = chart.backend_coord(&mm((x + r, z)));
            (b.0 - a.0).max(1)
        };
        let circles: Vec<Circle<(f64, f64), i32>> = (0..particles.x.len())
            .map(|i| {
                let (x, z, r) = (particles.x[i], particles.z[i], particles.radius[i]);
                Circle::new(
                    mm((x, z)),
                    px(x, z, r),
                    RGBColor(150, 150, 150).stroke_width(1),
                )
            })
            .collect();
        chart.draw_series(circles).map_err(draw_err)?;
        if f_max > 0.0 {
            chart
                .draw_series((0..contacts.force.len()).filter_map(|i| {
                    let f = contacts.force[i];
                    (f.is_finite() && f > 0.0).then(|| {
                        let width = (1.0 + 9.0 * f / f_max).round() as u32;
                        PathElement::new(
                            vec![
                                mm((contacts.x1[i], contacts.z1[i])),
                                mm((contacts.x2[i], contacts.z2[i])),
                            ],
                            RGBColor(20, 20, 120).stroke_width(width),
                        )
                    })
                }))
                .map_err(draw_err)?;
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![mm((x0, ground)), mm((x1, ground))],
                RGBColor(0, 120, 200).stroke_width(1),
            )))
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![mm((pile.x, pile.z_tip)), mm((pile.x, pile.z_top))],
                RGBColor(200, 0, 0).stroke_width(4),
            )))
            .map_err(draw_err)?;
        root.present().map_err(draw_err)?;
    }
    write_png(path, &buf, w, h).with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_line_of_a_linear_field_is_straight_and_skips_the_pile() {
        let xs: Vec<f64> = (0..5).map(|i| i as f64).collect();
        let zs: Vec<f64> = (0..3).map(|j| j as f64).collect();
        let v: Vec<f64> = (0..15).map(|k| (k % 5) as f64).collect();
        let far = Pile {
            x: 10.0,
            z_tip: 0.0,
            z_top: 2.0,
        };
        let segs = iso_segments(&xs, &zs, &v, 1.5, &far);
        assert_eq!(segs.len(), 2);
        assert!(segs
            .iter()
            .all(|(a, b)| (a.0 - 1.5).abs() < 1e-12 && (b.0 - 1.5).abs() < 1e-12));
        let pile = Pile {
            x: 1.5,
            z_tip: 1.5,
            z_top: 2.0,
        };
        assert_eq!(iso_segments(&xs, &zs, &v, 1.5, &pile).len(), 1);
    }
}
