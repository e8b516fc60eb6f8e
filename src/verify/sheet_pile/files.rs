//! The files a sheet-pile run folder holds (the interface of the head-level observer):
//!
//! * `flow_vs_exit_gradient.csv`: one row per head level held ([`HeadCurve`]);
//! * `head_field_<k>.csv`: the fluid cells of level k ([`HeadField`]);
//! * `head_contacts_<k>.csv`: particle–particle contacts at the level's end ([`Contacts`]);
//! * `head_particles_<k>.csv`: particle centres and radii ([`Particles`]);
//! * `summary.json`: `results` (level 0 at the top level, every level in `head_levels`) and
//!   `parameters`, the resolved case.
//!
//! Units: m, Pa, m/s, m³/s per metre of slab width, N. Every reader names the file and the
//! column (or key) of a missing or malformed entry.

use std::path::Path;

use anyhow::{bail, Context, Result};
use serde_json::Value;

use crate::verify::column::read_columns;

/// `flow_vs_exit_gradient.csv`.
pub const CURVE_FILE: &str = "flow_vs_exit_gradient.csv";

/// The columns of [`CURVE_FILE`], in file order (as the observer writes them).
pub use crate::observe::exit_gradient::CURVE_COLUMNS;

/// `head_field_<k>.csv`.
pub fn field_file(level: usize) -> String {
    format!("head_field_{level}.csv")
}

/// `head_contacts_<k>.csv`.
pub fn contacts_file(level: usize) -> String {
    format!("head_contacts_{level}.csv")
}

/// `head_particles_<k>.csv`.
pub fn particles_file(level: usize) -> String {
    format!("head_particles_{level}.csv")
}

/// One head level held (a row of [`CURVE_FILE`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadLevel {
    /// Level index, from 0.
    pub level: usize,
    /// Excess pressure on the upstream surface kb [Pa].
    pub p_upstream: f64,
    /// Exit gradient i_e [-] (SPEC Eq. 7.2).
    pub exit_gradient: f64,
    /// Discharge through the downstream surface q [m³/s/m].
    pub flow_rate: f64,
    /// Largest rise of the particles beside the pile downstream [m].
    pub max_particle_rise: f64,
    /// Whether the level reached a steady state.
    pub steady: bool,
    /// Whether the level went quick.
    pub quick: bool,
    /// Time held at the level [s].
    pub time_s: f64,
    /// Mean and minimum porosity of the fluid cells at the level's end [-].
    pub mean_porosity: f64,
    pub min_porosity: f64,
}

/// The rows of [`CURVE_FILE`], in level order.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadCurve {
    pub levels: Vec<HeadLevel>,
}

fn flag(file: &Path, row: usize, column: &str, v: f64) -> Result<bool> {
    if v == 0.0 || v == 1.0 {
        Ok(v == 1.0)
    } else {
        bail!(
            "{}: row {}, column `{column}`: {v} is not 0 or 1",
            file.display(),
            row + 2
        )
    }
}

impl HeadCurve {
    /// Read [`CURVE_FILE`] at `file`.
    pub fn read(file: &Path) -> Result<Self> {
        let c = read_columns(file, &CURVE_COLUMNS)?;
        if c[0].is_empty() {
            bail!("{}: no rows (one per head level expected)", file.display());
        }
        let mut levels = Vec::with_capacity(c[0].len());
        #[allow(clippy::needless_range_loop)] // every column is indexed by the row
        for i in 0..c[0].len() {
            let level = c[0][i];
            if !(level >= 0.0 && level.fract() == 0.0) {
                bail!(
                    "{}: row {}, column `level`: {level} is not a level index",
                    file.display(),
                    i + 2
                );
            }
            if level as usize != i {
                bail!(
                    "{}: row {}, column `level`: {level}, expected {i} (levels in order from 0)",
                    file.display(),
                    i + 2
                );
            }
            levels.push(HeadLevel {
                level: i,
                p_upstream: c[1][i],
                exit_gradient: c[2][i],
                flow_rate: c[3][i],
                max_particle_rise: c[4][i],
                steady: flag(file, i, "steady", c[5][i])?,
                quick: flag(file, i, "quick", c[6][i])?,
                time_s: c[7][i],
                mean_porosity: c[8][i],
                min_porosity: c[9][i],
            });
        }
        Ok(HeadCurve { levels })
    }

    /// The first level that went quick.
    pub fn first_quick(&self) -> Option<&HeadLevel> {
        self.levels.iter().find(|l| l.quick)
    }
}

/// `head_field_<k>.csv`: the cells of a structured nx × nz mesh, i fastest from the
/// bottom-left.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadField {
    pub nx: usize,
    pub nz: usize,
    /// Cell centres [m].
    pub x: Vec<f64>,
    pub z: Vec<f64>,
    /// Excess pressure [Pa].
    pub p: Vec<f64>,
    /// Porosity [-].
    pub porosity: Vec<f64>,
    /// Interstitial velocity [m/s].
    pub ux: Vec<f64>,
    pub uz: Vec<f64>,
}

impl HeadField {
    /// Read the field at `file`; nx is the number of leading rows in the bottom row of cells.
    pub fn read(file: &Path) -> Result<Self> {
        let c = read_columns(file, &["x", "z", "p", "porosity", "ux", "uz"])?;
        let mut it = c.into_iter();
        let mut next = || it.next().unwrap_or_default();
        let (x, z, p, porosity, ux, uz) = (next(), next(), next(), next(), next(), next());
        if x.is_empty() {
            bail!("{}: no rows (one per fluid cell expected)", file.display());
        }
        let scale = x
            .iter()
            .chain(&z)
            .map(|v| v.abs())
            .fold(0.0, f64::max)
            .max(1e-30);
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * scale;
        let nx = z.iter().take_while(|v| same(**v, z[0])).count();
        if x.len() % nx != 0 {
            bail!(
                "{}: {} rows is not a multiple of the {nx} cells of the bottom row (column `z`)",
                file.display(),
                x.len()
            );
        }
        let nz = x.len() / nx;
        for j in 0..nz {
            for i in 0..nx {
                let k = j * nx + i;
                if !same(x[k], x[i]) {
                    bail!(
                        "{}: row {}, column `x`: {} differs from {} of the bottom row (not a \
                         structured mesh, i fastest)",
                        file.display(),
                        k + 2,
                        x[k],
                        x[i]
                    );
                }
                if !same(z[k], z[j * nx]) || (j > 0 && z[k] <= z[(j - 1) * nx]) {
                    bail!(
                        "{}: row {}, column `z`: {} breaks the rows of a structured mesh",
                        file.display(),
                        k + 2,
                        z[k]
                    );
                }
            }
        }
        if (1..nx).any(|i| x[i] <= x[i - 1]) {
            bail!(
                "{}: column `x` does not increase along the bottom row",
                file.display()
            );
        }
        Ok(HeadField {
            nx,
            nz,
            x,
            z,
            p,
            porosity,
            ux,
            uz,
        })
    }

    /// Cell (i, j) index.
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.nx + i
    }

    /// Cell size (dx, dz) [m] from the centre spacing (a single cell in a direction
    /// takes the other direction's size).
    pub fn cell_size(&self) -> (f64, f64) {
        let dx = (self.nx > 1).then(|| self.x[1] - self.x[0]);
        let dz = (self.nz > 1).then(|| self.z[self.nx] - self.z[0]);
        match (dx, dz) {
            (Some(a), Some(b)) => (a, b),
            (Some(a), None) => (a, a),
            (None, Some(b)) => (b, b),
            (None, None) => (1.0, 1.0),
        }
    }

    /// The domain [x0, x1] × [z0, z1] [m] covered by the cells.
    pub fn bounds(&self) -> (f64, f64, f64, f64) {
        let (dx, dz) = self.cell_size();
        let last = self.x.len() - 1;
        (
            self.x[0] - 0.5 * dx,
            self.x[last] + 0.5 * dx,
            self.z[0] - 0.5 * dz,
            self.z[last] + 0.5 * dz,
        )
    }
}

/// `head_contacts_<k>.csv`: the contact network (may have no rows, e.g. at quick).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Contacts {
    /// Centres of the two particles [m].
    pub x1: Vec<f64>,
    pub z1: Vec<f64>,
    pub x2: Vec<f64>,
    pub z2: Vec<f64>,
    /// Normal force [N].
    pub force: Vec<f64>,
}

impl Contacts {
    pub fn read(file: &Path) -> Result<Self> {
        let c = read_columns(file, &["x1", "z1", "x2", "z2", "force"])?;
        let mut it = c.into_iter();
        let mut next = || it.next().unwrap_or_default();
        Ok(Contacts {
            x1: next(),
            z1: next(),
            x2: next(),
            z2: next(),
            force: next(),
        })
    }
}

/// `head_particles_<k>.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Particles {
    /// Centres [m].
    pub x: Vec<f64>,
    pub z: Vec<f64>,
    /// Radii [m].
    pub radius: Vec<f64>,
}

impl Particles {
    pub fn read(file: &Path) -> Result<Self> {
        let c = read_columns(file, &["x", "z", "radius"])?;
        let mut it = c.into_iter();
        let mut next = || it.next().unwrap_or_default();
        let (x, z, radius) = (next(), next(), next());
        if x.is_empty() {
            bail!("{}: no rows (one per particle expected)", file.display());
        }
        if let Some(i) = radius.iter().position(|r| !(r.is_finite() && *r > 0.0)) {
            bail!(
                "{}: row {}, column `radius`: {} is not a positive radius",
                file.display(),
                i + 2,
                radius[i]
            );
        }
        Ok(Particles { x, z, radius })
    }

    /// Sauter mean diameter Σd³/Σd² [m] (the diameter of Kozeny–Carman for a size
    /// distribution; d itself for equal spheres).
    pub fn sauter_diameter(&self) -> f64 {
        let (d3, d2) = self.radius.iter().fold((0.0, 0.0), |(a, b), r| {
            let d = 2.0 * r;
            (a + d * d * d, b + d * d)
        });
        d3 / d2
    }
}

/// `summary.json` of the run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    path: std::path::PathBuf,
    pub json: Value,
}

impl RunSummary {
    pub fn read(file: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(file)
            .with_context(|| format!("cannot read {}", file.display()))?;
        let json = serde_json::from_str(&text)
            .with_context(|| format!("{} is not valid JSON", file.display()))?;
        Ok(RunSummary {
            path: file.to_path_buf(),
            json,
        })
    }

    fn pointer(key: &str) -> String {
        format!("/{}", key.replace('.', "/"))
    }

    /// The value at dotted `key` (`results.exit_gradient`, `parameters.mesh.lengths.0`).
    pub fn get(&self, key: &str) -> Option<&Value> {
        self.json.pointer(&Self::pointer(key))
    }

    /// The number at dotted `key`.
    pub fn number(&self, key: &str) -> Result<f64> {
        self.get(key)
            .and_then(Value::as_f64)
            .with_context(|| format!("{}: `{key}` missing or not a number", self.path.display()))
    }

    /// The boolean at dotted `key`.
    pub fn flag(&self, key: &str) -> Result<bool> {
        self.get(key)
            .and_then(Value::as_bool)
            .with_context(|| format!("{}: `{key}` missing or not a boolean", self.path.display()))
    }

    /// The number at dotted `key`, `None` for null.
    pub fn optional(&self, key: &str) -> Result<Option<f64>> {
        match self.get(key) {
            Some(Value::Null) => Ok(None),
            _ => self.number(key).map(Some),
        }
    }

    /// |`parameters.dem.gravity`| [m/s²].
    pub fn gravity(&self) -> Result<f64> {
        let g: Vec<f64> = (0..3)
            .map(|i| self.number(&format!("parameters.dem.gravity.{i}")))
            .collect::<Result<_>>()?;
        Ok(g.iter().map(|v| v * v).sum::<f64>().sqrt())
    }

    /// The file it was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }
}
