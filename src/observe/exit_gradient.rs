//! `exit_gradient`: seepage under a structure (SPEC §4.4) — per level of the head
//! schedule, the discharge out of the downstream surface, the exit gradient beside the
//! structure, the porosities, and the lift of the grains there (the quick condition).
//!
//! At the end of each level (and of the stage, for a run without `[head]`):
//!
//! * **discharge** q [m³/s per m of width] = Σ n·U·A / W over the cells behind the
//!   `outflow` part (SPEC §4.4: q = Σ_{cells 66–71} n U_y Δx), outward positive, W the
//!   part's extent across the flow;
//! * **exit gradient** i_e = (p_b − p_s)/(ρ_f g Δz) (SPEC Eq. 7.2 with the last element
//!   the exit cell): the head lost across the exit cell (the top cell on the downstream
//!   side of the pile, height Δz), p_s the pressure of the outflow surface and p_b that of
//!   the cell's bottom face, from the series law of the solvers' face fluxes
//!   ([`VerticalLine::pressure_at`]);
//! * **porosities**: mean and minimum over all fluid cells, and the Darcy discharges at
//!   them, q_D = k(n)·h_L·n_f/n_d (Eq. 7.1) with h_L = (p_upstream − p_s)/(ρ_f g) and the
//!   Kozeny–Carman permeability of Ergun's viscous term,
//!   k(n) = ρ_f g d² n³/(150 μ (1 − n)²) [m/s] (d the Sauter mean diameter; SPEC §4.4:
//!   0.01715 m/s at n = 0.437, d = 1 mm);
//! * **lift**: the largest rise of the particles that were `beside` the pile at the
//!   start of the run stage; above `lift` the sand is lifted (quick), and with `stop` the
//!   run stage ends. The exit gradient of a lifted level is the median of those of its
//!   steps while its grains had risen by less than a tenth of `lift`.
//!
//! Files: `flow_vs_exit_gradient.csv` (one row per level:
//! `level,p_upstream,exit_gradient,flow_rate,max_particle_rise,steady,quick,time_s,
//! mean_porosity,min_porosity`), and per level k `head_field_<k>.csv` (`x,z,p,porosity,
//! ux,uz` per cell; z is the vertical, x the first horizontal axis), `head_contacts_<k>.csv`
//! (`x1,z1,x2,z2,force` per particle–particle contact) and `head_particles_<k>.csv`
//! (`x,z,radius`). Results: those of the first level at the top (`flow_rate_per_width_m2_s`,
//! `exit_gradient`, `mean_porosity`, `min_porosity`, `darcy_flow_rate_mean_porosity_m2_s`,
//! `darcy_flow_rate_min_porosity_m2_s`), `head_levels` (every level), `quick_condition`,
//! `quick_exit_gradient`, `quick_p_upstream_pa`, `exit_cell_height_m`.

use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

use super::discharge::FacePlane;
use super::line::VerticalLine;
use super::{
    pack, unpack, FluidView, ObserveError, Observer, ObserverState, RunInfo, StepView, Verdict,
};
use crate::case::fluid::PressureBc;
use crate::case::head::HeadLevel;
use crate::case::observe::{Axis, ExitGradientSpec, LineSpec, StageName};
use crate::coupling::CellGrid;
use crate::output::{RunDir, SeriesWriter};

/// The columns of `flow_vs_exit_gradient.csv`, in file order.
pub const CURVE_COLUMNS: [&str; 10] = [
    "level",
    "p_upstream",
    "exit_gradient",
    "flow_rate",
    "max_particle_rise",
    "steady",
    "quick",
    "time_s",
    "mean_porosity",
    "min_porosity",
];

/// The record of one level.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct LevelRecord {
    index: usize,
    p_upstream: f64,
    exit_gradient: f64,
    flow_rate: f64,
    rise: f64,
    steady: bool,
    quick: bool,
    time: f64,
    mean_n: f64,
    min_n: f64,
}

/// What a checkpoint keeps of an [`ExitGradient`]: the particles watched (chosen by their
/// positions at the start of the stage) and what the levels so far gathered.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ExitGradientState {
    /// (particle, its height at the start of the stage [m]).
    watched: Vec<(usize, f64)>,
    records: Vec<LevelRecord>,
    quick: Option<LevelRecord>,
    /// Rise of the watched particles at the start of the current level [m].
    level_rise0: f64,
    /// The current level's exit gradients before its grains rose (see `onset`).
    onset: Vec<f64>,
}

pub struct ExitGradient {
    name: String,
    file: String,
    out: RunDir,
    spec: ExitGradientSpec,
    /// ρ_f [kg/m³], μ [Pa s], |g| [m/s²], Sauter mean d [m].
    rho: f64,
    mu: f64,
    g: f64,
    d: f64,
    /// Pressure of the outflow surface [Pa].
    p_surface: f64,
    /// The face of the outflow part: its normal axis and outward sign.
    out_axis: usize,
    out_sign: f64,
    out_box: ([f64; 3], [f64; 3]),
    lift: f64,
    /// The `cfd.baffles` planes: (normal axis, position [m]).
    baffles: Vec<(usize, f64)>,
    /// The point of the exit cell used (`cell`, or the default) [m].
    exit_point: [f64; 3],
    plane: Option<FacePlane>,
    line: Option<VerticalLine>,
    /// Height (from the bed base) of the exit cell's bottom face and its top face [m].
    exit_faces: (f64, f64),
    watched: Vec<(usize, f64)>,
    writer: Option<SeriesWriter>,
    records: Vec<LevelRecord>,
    quick: Option<LevelRecord>,
    p_line: Vec<f64>,
    /// Rise of the watched particles at the start of the current level [m].
    level_rise0: f64,
    /// The exit gradients of the current level's steps while its grains had risen by less
    /// than a tenth of `lift`; their median is the gradient the sand was held at when it
    /// went quick (robust to the transients of a fresh fluid and of moving grains).
    onset: Vec<f64>,
}

impl ExitGradient {
    pub fn new(name: &str, spec: &ExitGradientSpec, run: &RunInfo, out: &RunDir) -> Self {
        let file = spec
            .file
            .clone()
            .unwrap_or_else(|| "flow_vs_exit_gradient.csv".into());
        let case = run.case;
        let cc = case.coupled.as_ref();
        let setup = &case.dem;
        let (s3, s2) = setup.particles.iter().fold((0.0, 0.0), |(a, b), p| {
            (a + p.radius.powi(3), b + p.radius.powi(2))
        });
        let d_max = setup
            .particles
            .iter()
            .map(|p| 2.0 * p.radius)
            .fold(0.0, f64::max);
        let part = cc.and_then(|c| c.cfd.patches.part(&spec.outflow));
        let (face, p_surface, out_box) = match part {
            Some((f, p)) => (
                Some(f),
                match p.p {
                    Some(PressureBc::FixedValue { value }) => value,
                    _ => 0.0,
                },
                (
                    [p.from[0], p.from[1], p.from[2]],
                    [p.to[0], p.to[1], p.to[2]],
                ),
            ),
            None => (None, 0.0, ([f64::MIN; 3], [f64::MAX; 3])),
        };
        ExitGradient {
            name: name.to_string(),
            file,
            out: out.clone(),
            spec: spec.clone(),
            rho: cc.map_or(f64::NAN, |c| c.fluid.density),
            mu: cc.map_or(f64::NAN, |c| c.fluid.viscosity),
            g: setup.gravity.norm(),
            d: if s2 > 0.0 { 2.0 * s3 / s2 } else { f64::NAN },
            p_surface,
            out_axis: face.map_or(run.vertical, |f| f.axis()),
            out_sign: face.map_or(1.0, |f| f.sign()),
            out_box,
            lift: spec.lift.unwrap_or(d_max),
            baffles: cc.map_or(Vec::new(), |c| {
                c.cfd
                    .baffles
                    .iter()
                    .map(|b| (b.axis.index(), b.position))
                    .collect()
            }),
            exit_point: [f64::NAN; 3],
            plane: None,
            line: None,
            exit_faces: (f64::NAN, f64::NAN),
            watched: Vec::new(),
            writer: None,
            records: Vec::new(),
            quick: None,
            p_line: Vec::new(),
            level_rise0: 0.0,
            onset: Vec::new(),
        }
    }

    fn err(&self, file: &str, e: std::io::Error) -> ObserveError {
        ObserveError::io(&self.name, file, e)
    }

    /// Kozeny–Carman permeability k(n) = ρ g d² n³/(150 μ (1 − n)²) [m/s].
    fn permeability(&self, n: f64) -> f64 {
        self.rho * self.g * self.d * self.d * n.powi(3) / (150.0 * self.mu * (1.0 - n).powi(2))
    }

    /// Darcy discharge of the flow net at porosity n under `p_upstream` [m²/s].
    fn darcy(&self, n: f64, p_upstream: f64) -> f64 {
        self.permeability(n) * (p_upstream - self.p_surface) / (self.rho * self.g)
            * self.spec.flow_net_ratio
    }

    /// The largest rise of the watched particles [m].
    fn rise(&self, view: &StepView) -> f64 {
        let v = view.run.vertical;
        let x = view.dem.positions();
        self.watched
            .iter()
            .map(|&(i, z0)| x[i][v] - z0)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Exit gradient of the step (head loss over the exit cell / its height; NaN without
    /// an exit cell): all a step needs, the rest is measured at the end of a level.
    fn exit_gradient(&mut self, f: &FluidView) -> f64 {
        let Some(line) = &self.line else {
            return f64::NAN;
        };
        line.sample(f.pressure, &mut self.p_line);
        let (hb, ht) = self.exit_faces;
        let p_b = line.pressure_at(hb, &self.p_line, f.ksl, f.porosity);
        (p_b - self.p_surface) / (self.rho * self.g * (ht - hb))
    }

    /// Exit gradient, discharge per width, mean and min porosity of the step.
    fn measure(&mut self, f: &FluidView) -> (f64, f64, f64, f64) {
        if self.plane.is_none() || self.line.is_none() {
            return (f64::NAN, f64::NAN, f64::NAN, f64::NAN);
        }
        let i_e = self.exit_gradient(f);
        let plane = self.plane.as_ref().expect("checked above");
        let q = self.out_sign * plane.discharge(f, self.out_axis);
        let q = q / plane.width.filter(|w| *w > 0.0).unwrap_or(1.0);
        let n = f.porosity;
        let mean = n.iter().sum::<f64>() / n.len().max(1) as f64;
        let min = n.iter().copied().fold(f64::INFINITY, f64::min);
        (i_e, q, mean, min)
    }

    /// Record the state at the end of `level` (or of the stage) and write its files.
    fn record(
        &mut self,
        view: &StepView,
        level: Option<HeadLevel>,
        steady: bool,
    ) -> Result<(), ObserveError> {
        let Some(f) = view.fluid else {
            return Ok(());
        };
        let (i_e, q, mean_n, min_n) = self.measure(&f);
        let rise = self.rise(view);
        let index = level.map_or(self.records.len(), |l| l.index);
        let quick = rise > self.lift;
        // Once the grains beside the pile break away the exit cell empties and its field
        // is a transient; the gradient of a quick level is the median of those held before
        // its grains had risen by a tenth of the lift threshold.
        let i_e = match (quick, median(&self.onset)) {
            (true, Some(onset)) => onset,
            _ => i_e,
        };
        let rec = LevelRecord {
            index,
            p_upstream: level.map_or(f64::NAN, |l| l.pressure),
            exit_gradient: i_e,
            flow_rate: q,
            rise,
            steady,
            quick,
            time: view.t - view.stage.level_t0,
            mean_n,
            min_n,
        };
        if rec.quick && self.quick.is_none() {
            self.quick = Some(rec);
        }
        if let Some(w) = self.writer.as_mut() {
            w.row(&[
                rec.index as f64,
                rec.p_upstream,
                rec.exit_gradient,
                rec.flow_rate,
                rec.rise,
                f64::from(u8::from(rec.steady)),
                f64::from(u8::from(rec.quick)),
                rec.time,
                rec.mean_n,
                rec.min_n,
            ])
            .map_err(|e| ObserveError::io(&self.name, &self.file, e))?;
        }
        self.records.push(rec);
        self.level_rise0 = rise;
        self.onset.clear();
        self.write_level_files(view, &f, index)
    }

    /// `head_field_<k>.csv`, `head_contacts_<k>.csv`, `head_particles_<k>.csv`.
    fn write_level_files(
        &self,
        view: &StepView,
        f: &FluidView,
        k: usize,
    ) -> Result<(), ObserveError> {
        let v = view.run.vertical;
        let hz = if v == 0 { 1 } else { 0 };
        let name = format!("head_field_{k}.csv");
        let mut w = SeriesWriter::create(
            &self.out.file(&name),
            &["x", "z", "p", "porosity", "ux", "uz"],
        )
        .map_err(|e| self.err(&name, e))?;
        for c in 0..f.porosity.len() {
            let x = f.grid.centre(c);
            let u = f.velocity[c];
            w.row(&[x[hz], x[v], f.pressure[c], f.porosity[c], u[hz], u[v]])
                .map_err(|e| self.err(&name, e))?;
        }
        w.finish().map_err(|e| self.err(&name, e))?;
        let pos = view.dem.positions();
        let n = pos.len();
        let name = format!("head_contacts_{k}.csv");
        let mut w = SeriesWriter::create(&self.out.file(&name), &["x1", "z1", "x2", "z2", "force"])
            .map_err(|e| self.err(&name, e))?;
        for c in view.dem.contact_forces() {
            if c.b < n {
                let (a, b) = (pos[c.a], pos[c.b]);
                w.row(&[a[hz], a[v], b[hz], b[v], c.normal_force])
                    .map_err(|e| self.err(&name, e))?;
            }
        }
        w.finish().map_err(|e| self.err(&name, e))?;
        let name = format!("head_particles_{k}.csv");
        let mut w = SeriesWriter::create(&self.out.file(&name), &["x", "z", "radius"])
            .map_err(|e| self.err(&name, e))?;
        for (x, r) in pos.iter().zip(view.dem.radii()) {
            w.row(&[x[hz], x[v], *r]).map_err(|e| self.err(&name, e))?;
        }
        w.finish().map_err(|e| self.err(&name, e))
    }

    /// The centre of the cell behind the outflow part next to the nearest baffle plane
    /// across it (the top cell beside the pile): along the baffle's normal half a cell
    /// into the part from the plane, along the outflow normal half a cell inside the
    /// boundary, along the third axis the part's middle.
    fn default_cell(&self, grid: &CellGrid) -> [f64; 3] {
        let a = self.out_axis;
        let (lo, hi) = self.out_box;
        let mut c = [0.0; 3];
        for k in 0..3 {
            let end = grid.origin[k] + grid.dims[k] as f64 * grid.spacing[k];
            c[k] = 0.5 * (lo[k].max(grid.origin[k]) + hi[k].min(end));
        }
        let boundary = if self.out_sign > 0.0 {
            grid.origin[a] + grid.dims[a] as f64 * grid.spacing[a]
        } else {
            grid.origin[a]
        };
        c[a] = boundary - self.out_sign * 0.5 * grid.spacing[a];
        let nearest = self
            .baffles
            .iter()
            .filter(|(b, _)| *b != a)
            .map(|&(b, p)| ((p - lo[b]).abs().min((p - hi[b]).abs()), b, p))
            .min_by(|x, y| x.0.total_cmp(&y.0));
        if let Some((_, b, p)) = nearest {
            // Into the part: towards its middle from the plane.
            let into = if 0.5 * (lo[b] + hi[b]) >= p {
                1.0
            } else {
                -1.0
            };
            c[b] = p + into * 0.5 * grid.spacing[b];
        }
        c
    }

    fn level_json(&self, r: &LevelRecord) -> Value {
        json!({
            "level": r.index,
            "p_upstream_pa": r.p_upstream,
            "exit_gradient": r.exit_gradient,
            "flow_rate_per_width_m2_s": r.flow_rate,
            "mean_porosity": r.mean_n,
            "min_porosity": r.min_n,
            "darcy_flow_rate_mean_porosity_m2_s": self.darcy(r.mean_n, r.p_upstream),
            "darcy_flow_rate_min_porosity_m2_s": self.darcy(r.min_n, r.p_upstream),
            "max_particle_rise_m": r.rise,
            "steady": r.steady,
            "quick": r.quick,
            "time_s": r.time,
        })
    }
}

impl Observer for ExitGradient {
    fn stage(&self) -> StageName {
        StageName::Run
    }

    fn start(&mut self, view: &StepView) -> Result<(), ObserveError> {
        let v = view.run.vertical;
        if let Some(f) = &view.fluid {
            let grid = f.grid;
            let a = self.out_axis;
            let (lo, hi) = self.out_box;
            // Per metre of the out-of-plane thickness: the axis one cell thick (plane
            // strain); in a 3D box the axis after the outflow's normal.
            let width = (0..3)
                .find(|&b| b != a && grid.dims[b] == 1)
                .unwrap_or((a + 2) % 3);
            self.plane = Some(FacePlane::of_side(
                grid,
                a,
                self.out_sign,
                lo,
                hi,
                Some(Axis::from_index(width)),
            ));
            let others: Vec<usize> = (0..3).filter(|&b| b != v).collect();
            let c = self.spec.cell.unwrap_or_else(|| self.default_cell(grid));
            self.exit_point = c;
            let line = VerticalLine::new(
                grid,
                v,
                view.run.bed_base,
                &LineSpec {
                    at: Some([c[others[0]], c[others[1]]]),
                },
            );
            // The exit cell: the cell of the line holding `cell`.
            let h = c[v] - view.run.bed_base;
            let dz = grid.spacing[v];
            let k = line
                .heights
                .iter()
                .position(|&zc| (h - zc).abs() <= 0.5 * dz)
                .unwrap_or(line.heights.len().saturating_sub(1));
            let zc = line.heights.get(k).copied().unwrap_or(f64::NAN);
            self.exit_faces = (zc - 0.5 * dz, zc + 0.5 * dz);
            self.line = Some(line);
        }
        let pos = view.dem.positions();
        self.watched = (0..pos.len())
            .filter(|&i| self.spec.beside.contains(&pos[i]))
            .map(|i| (i, pos[i][v]))
            .collect();
        self.writer = Some(
            SeriesWriter::start(
                &self.out.file(&self.file),
                &CURVE_COLUMNS,
                view.stage.resumed,
            )
            .map_err(|e| self.err(&self.file, e))?,
        );
        Ok(())
    }

    fn observe(&mut self, view: &StepView) -> Result<Verdict, ObserveError> {
        if self.watched.is_empty() {
            return Ok(Verdict::Continue);
        }
        let rise = self.rise(view);
        if rise - self.level_rise0 < 0.1 * self.lift {
            if let Some(f) = view.fluid {
                let i_e = self.exit_gradient(&f);
                if i_e.is_finite() {
                    self.onset.push(i_e);
                }
            }
        }
        if self.spec.stop && rise > self.lift {
            return Ok(Verdict::Stop(format!(
                "the sand beside the structure is lifted by more than {:e} m (quick)",
                self.lift
            )));
        }
        Ok(Verdict::Continue)
    }

    fn level_end(
        &mut self,
        view: &StepView,
        level: HeadLevel,
        steady: bool,
    ) -> Result<(), ObserveError> {
        self.record(view, Some(level), steady)
    }

    fn save(&self) -> Result<ObserverState, ObserveError> {
        let state = ExitGradientState {
            watched: self.watched.clone(),
            records: self.records.clone(),
            quick: self.quick,
            level_rise0: self.level_rise0,
            onset: self.onset.clone(),
        };
        pack(&self.name, &state)
    }

    fn restore(&mut self, _view: &StepView, state: &[u8]) -> Result<(), ObserveError> {
        let state: ExitGradientState = unpack(&self.name, state)?;
        self.watched = state.watched;
        self.records = state.records;
        self.quick = state.quick;
        self.level_rise0 = state.level_rise0;
        self.onset = state.onset;
        Ok(())
    }

    fn finish(
        &mut self,
        view: &StepView,
        results: &mut Map<String, Value>,
    ) -> Result<(), ObserveError> {
        // A stage without a head schedule, or one stopped inside a level: record its end.
        let current = view.stage.level;
        let recorded = current.is_some_and(|l| self.records.iter().any(|r| r.index == l.index));
        if !recorded && (current.is_some() || self.records.is_empty()) {
            self.record(view, current, false)?;
        }
        if let Some(w) = self.writer.take() {
            w.finish().map_err(|e| self.err(&self.file, e))?;
        }
        if let Some(first) = self.records.first() {
            if let Value::Object(m) = self.level_json(first) {
                for (k, v) in m {
                    if !matches!(k.as_str(), "level" | "steady" | "quick" | "time_s") {
                        results.insert(k, v);
                    }
                }
            }
        }
        let levels: Vec<Value> = self.records.iter().map(|r| self.level_json(r)).collect();
        results.insert("head_levels".into(), Value::Array(levels));
        results.insert("quick_condition".into(), json!(self.quick.is_some()));
        results.insert(
            "quick_exit_gradient".into(),
            json!(self.quick.map(|q| q.exit_gradient)),
        );
        results.insert(
            "quick_p_upstream_pa".into(),
            json!(self.quick.map(|q| q.p_upstream)),
        );
        results.insert(
            "exit_cell_height_m".into(),
            json!(self.exit_faces.1 - self.exit_faces.0),
        );
        results.insert("exit_cell_point_m".into(), json!(self.exit_point));
        results.insert("lift_threshold_m".into(), json!(self.lift));
        results.insert("watched_particles".into(), json!(self.watched.len()));
        Ok(())
    }
}

/// Median of `v` (`None` when empty).
fn median(v: &[f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = s.len() / 2;
    Some(if s.len() % 2 == 1 {
        s[m]
    } else {
        0.5 * (s[m - 1] + s[m])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The state comes back bit for bit, NaN (a stage without a schedule) and infinities
    /// included.
    #[test]
    fn the_state_round_trips_exactly() {
        let rec = |index: usize, p_upstream: f64| LevelRecord {
            index,
            p_upstream,
            exit_gradient: f64::INFINITY,
            flow_rate: -0.0,
            rise: f64::NEG_INFINITY,
            steady: true,
            quick: index > 0,
            time: 1.0 / 3.0,
            mean_n: 0.41,
            min_n: f64::MIN_POSITIVE,
        };
        let state = ExitGradientState {
            watched: vec![(3, 0.0295), (7, -1e-300)],
            records: vec![rec(0, f64::NAN), rec(1, 300.0)],
            quick: Some(rec(1, 300.0)),
            level_rise0: 2.5e-5,
            onset: vec![0.48, f64::NAN, 1.1],
        };
        let bytes = pack("exit", &state).unwrap();
        let back: ExitGradientState = unpack("exit", &bytes).unwrap();
        assert_eq!(pack("exit", &back).unwrap(), bytes);
        assert!(back.records[0].p_upstream.is_nan());
        assert_eq!(back.records[0].flow_rate.to_bits(), (-0.0f64).to_bits());
        assert_eq!(back.watched, state.watched);
        assert_eq!(back.quick, state.quick);
        let e = unpack::<ExitGradientState>("exit", &bytes[..bytes.len() - 1])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("observer `exit`: its checkpointed state cannot be read"),
            "{e}"
        );
    }
}
