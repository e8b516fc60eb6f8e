//! `vtk`: ParaView files of a stage (`crate::output::vtk`): the particles every `interval`
//! steps (`<stage>_particles.pvd` and its `.vtp` frames), the fluid cells at the same
//! steps in a coupled run (`<stage>_fluid.pvd`, `.vtr` frames), and the DEM walls once
//! (`walls.vtp`).
//!
//! A frame is written at the start of the stage, after every `interval`-th step and at its
//! end (when the last step was not a frame), each at the DEM time of the step, so the
//! streams of the two stages play one after the other in ParaView. Every `.pvd` is
//! complete after every frame: a run stopped at any point leaves readable files.
//!
//! Per particle: `radius`, `velocity`, `angular_velocity`, `fluid_force` (the fluid force
//! of the step, zero in a dry run), `contact_force` (magnitude of the resultant of the
//! normal contact forces: along the line of centres for a particle pair, along the
//! contact normal of the touching wall part for a wall), `tag`, `fixed`. Per cell: `p`,
//! `U`, `porosity`, `beta` = K_sl·ρ_f, `superficial_velocity`.
//!
//! A checkpoint saves the frames each stream has listed and the step of the last frame;
//! a resumed stage writes no start frame (it is on disk), rewrites each `.pvd` as it was
//! and numbers its next frames on from there.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

use super::{
    pack, unpack, FluidView, ObserveError, Observer, ObserverState, RunInfo, StepView, Verdict,
};
use crate::case::observe::{StageName, VtkSpec};
use crate::dem::geometry::walls::WallSet;
use crate::dem::setup::{BoxFace, WallShape};
use crate::output::vtk::{
    box_polygons, plane_polygon, write_walls, FluidFrame, FluidGrid, FluidSeries, ParticleFrame,
    ParticleSeries, StreamState, VtkError, WallPolygon,
};
use crate::output::RunDir;

/// Sides of the polygon drawn for a cylinder mantle and its caps.
const CYLINDER_SIDES: usize = 32;

/// What a checkpoint keeps of a [`VtkObserver`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct VtkState {
    /// The frames of the particle stream (none before the stage started).
    particles: Option<StreamState>,
    /// The frames of the fluid stream (none before its first frame).
    fluid: Option<StreamState>,
    /// Step of the last frame written.
    last_frame: Option<u64>,
}

pub struct VtkObserver {
    name: String,
    stage: StageName,
    interval: u64,
    fluid: bool,
    dir: std::path::PathBuf,
    /// Fluid density [kg/m³] (β = K_sl·ρ_f).
    rho_f: f64,
    tags: Vec<u32>,
    fixed: Vec<bool>,
    walls: WallSet,
    wall_polygons: Vec<WallPolygon>,
    particles: Option<ParticleSeries>,
    fluid_series: Option<FluidSeries>,
    /// Step of the last frame written.
    last_frame: Option<u64>,
}

impl VtkObserver {
    pub fn new(name: &str, spec: &VtkSpec, run: &RunInfo, out: &RunDir) -> Self {
        let case = run.case;
        VtkObserver {
            name: name.to_string(),
            stage: spec.stage,
            interval: spec.interval,
            fluid: spec.fluid,
            dir: out.path.clone(),
            rho_f: case.coupled.as_ref().map_or(0.0, |c| c.fluid.density),
            tags: case.dem.particles.iter().map(|p| p.tag).collect(),
            fixed: case.dem.particles.iter().map(|p| p.fixed).collect(),
            walls: WallSet::new(&case.dem.walls),
            wall_polygons: if spec.walls {
                wall_polygons(run)
            } else {
                Vec::new()
            },
            particles: None,
            fluid_series: None,
            last_frame: None,
        }
    }

    fn err(&self, e: VtkError) -> ObserveError {
        ObserveError::Vtk {
            observer: self.name.clone(),
            source: e,
        }
    }

    fn stream_stage(&self) -> &'static str {
        match self.stage {
            StageName::Settle => "settle",
            StageName::Run => "run",
        }
    }

    /// The fluid cells as a VTK grid.
    fn fluid_grid(&self, f: &FluidView) -> Result<FluidGrid, ObserveError> {
        let g = f.grid;
        FluidGrid::uniform(
            [g.origin.x, g.origin.y, g.origin.z],
            [g.spacing.x, g.spacing.y, g.spacing.z],
            g.dims,
        )
        .map_err(|e| self.err(e))
    }

    fn frame(&mut self, view: &StepView) -> Result<(), ObserveError> {
        let dem = view.dem;
        let time = dem.time();
        let pos = dem.positions();
        let n = pos.len();
        let mut contact = vec![Vector3::<f64>::zeros(); n];
        for c in dem.contact_forces() {
            if c.a >= n {
                continue;
            }
            let dir = if c.b < n {
                let d = pos[c.b] - pos[c.a];
                let len = d.norm();
                if len > 0.0 {
                    d / len
                } else {
                    Vector3::zeros()
                }
            } else {
                // A wall: the normal of the deepest touching part of that wall.
                let r = dem.radii()[c.a];
                self.walls
                    .parts_of(c.b - n)
                    .filter_map(|part| self.walls.contact(part, &pos[c.a], r))
                    .max_by(|x, y| x.overlap.total_cmp(&y.overlap))
                    .map_or(Vector3::zeros(), |g| g.normal)
            };
            // Compression pushes particle a away from the other body.
            contact[c.a] -= dir * c.normal_force;
            if c.b < n {
                contact[c.b] += dir * c.normal_force;
            }
        }
        let contact_mag: Vec<f64> = contact.iter().map(|f| f.norm()).collect();
        let zeros;
        let fluid_forces: &[Vector3<f64>] = match &view.fluid {
            Some(f) if f.particle_forces.len() == n => f.particle_forces,
            _ => {
                zeros = vec![Vector3::zeros(); n];
                &zeros
            }
        };
        let cast =
            |v: &[Vector3<f64>]| -> Vec<[f64; 3]> { v.iter().map(|x| [x.x, x.y, x.z]).collect() };
        let positions = cast(pos);
        let velocities = cast(dem.velocities());
        let angular = cast(dem.angular_velocities());
        let fluid_f = cast(fluid_forces);
        let mut tags = self.tags.clone();
        tags.resize(n, 0);
        let mut fixed = self.fixed.clone();
        fixed.resize(n, false);
        let frame = ParticleFrame {
            positions: &positions,
            radii: dem.radii(),
            velocities: &velocities,
            angular_velocities: &angular,
            fluid_forces: &fluid_f,
            contact_forces: &contact_mag,
            tags: &tags,
            fixed: Some(&fixed),
        };
        let r = match self.particles.as_mut() {
            Some(s) => s.write(time, &frame).map(|_| ()),
            None => Ok(()),
        };
        r.map_err(|e| self.err(e))?;
        if let (Some(f), true) = (&view.fluid, self.fluid) {
            if self.fluid_series.is_none() {
                let grid = self.fluid_grid(f)?;
                let s = FluidSeries::create(&self.dir, Some(self.stream_stage()), grid)
                    .map_err(|e| self.err(e))?;
                self.fluid_series = Some(s);
            }
            let velocity = cast(f.velocity);
            let beta: Vec<f64> = f.ksl.iter().map(|k| k * self.rho_f).collect();
            let frame = FluidFrame {
                porosity: f.porosity,
                velocity: &velocity,
                pressure: f.pressure,
                beta: &beta,
            };
            let r = match self.fluid_series.as_mut() {
                Some(s) => s.write(time, &frame).map(|_| ()),
                None => Ok(()),
            };
            r.map_err(|e| self.err(e))?;
        }
        self.last_frame = Some(view.step);
        Ok(())
    }
}

impl Observer for VtkObserver {
    fn stage(&self) -> StageName {
        self.stage
    }

    fn start(&mut self, view: &StepView) -> Result<(), ObserveError> {
        if !self.wall_polygons.is_empty() {
            write_walls(&self.dir.join("walls.vtp"), &self.wall_polygons)
                .map_err(|e| self.err(e))?;
        }
        let s = ParticleSeries::create(&self.dir, Some(self.stream_stage()))
            .map_err(|e| self.err(e))?;
        self.particles = Some(s);
        if view.stage.resumed {
            // The start frame is on disk; `restore` lists it again.
            return Ok(());
        }
        self.frame(view)
    }

    fn observe(&mut self, view: &StepView) -> Result<Verdict, ObserveError> {
        if view.step % self.interval == 0 {
            self.frame(view)?;
        }
        Ok(Verdict::Continue)
    }

    fn save(&self) -> Result<ObserverState, ObserveError> {
        let state = VtkState {
            particles: self.particles.as_ref().map(ParticleSeries::state),
            fluid: self.fluid_series.as_ref().map(FluidSeries::state),
            last_frame: self.last_frame,
        };
        pack(&self.name, &state)
    }

    fn restore(&mut self, view: &StepView, state: &[u8]) -> Result<(), ObserveError> {
        let state: VtkState = unpack(&self.name, state)?;
        let stage = Some(self.stream_stage());
        self.particles = match state.particles {
            Some(s) => Some(ParticleSeries::resume(&self.dir, stage, s).map_err(|e| self.err(e))?),
            None => None,
        };
        self.fluid_series = match (state.fluid, &view.fluid) {
            (Some(s), Some(f)) => {
                let grid = self.fluid_grid(f)?;
                Some(FluidSeries::resume(&self.dir, stage, grid, s).map_err(|e| self.err(e))?)
            }
            (Some(_), None) => {
                return Err(ObserveError::Checkpoint {
                    observer: self.name.clone(),
                    what: "restored",
                    reason: "it has fluid frames and the resumed stage has no fluid".into(),
                })
            }
            (None, _) => None,
        };
        self.last_frame = state.last_frame;
        Ok(())
    }

    fn finish(
        &mut self,
        view: &StepView,
        results: &mut Map<String, Value>,
    ) -> Result<(), ObserveError> {
        if self.particles.is_some() && self.last_frame != Some(view.step) {
            self.frame(view)?;
        }
        let mut r = Map::new();
        if let Some(s) = self.particles.take() {
            let s = s.finish();
            r.insert("particles_pvd".into(), json!(file_of(&s.pvd)));
            r.insert("frames".into(), json!(s.frames));
        }
        if let Some(s) = self.fluid_series.take() {
            r.insert("fluid_pvd".into(), json!(file_of(&s.finish().pvd)));
        }
        if !self.wall_polygons.is_empty() {
            r.insert("walls_vtp".into(), json!("walls.vtp"));
        }
        results.insert(self.name.clone(), Value::Object(r));
        Ok(())
    }
}

fn file_of(p: &std::path::Path) -> String {
    p.file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The walls of the case as polygons: a plane clipped to a box around the particles and
/// the mesh, a facet as given, a container without its open faces, a block's six faces,
/// a cylinder as a prism of [`CYLINDER_SIDES`] sides with its caps. Walls of spheres are
/// particles and draw nothing here.
fn wall_polygons(run: &RunInfo) -> Vec<WallPolygon> {
    let case = run.case;
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let mut grow = |x: [f64; 3], r: f64| {
        for a in 0..3 {
            lo[a] = lo[a].min(x[a] - r);
            hi[a] = hi[a].max(x[a] + r);
        }
    };
    for p in &case.dem.particles {
        grow([p.position.x, p.position.y, p.position.z], p.radius);
    }
    if let Some(c) = &case.coupled {
        let m = &c.mesh;
        if m.origin.len() == 3 && m.lengths.len() == 3 {
            grow([m.origin[0], m.origin[1], m.origin[2]], 0.0);
            grow(std::array::from_fn(|a| m.origin[a] + m.lengths[a]), 0.0);
        }
    }
    for w in &case.dem.walls {
        let mut pts = Vec::new();
        match &w.shape {
            WallShape::Facet { vertices, .. } => pts.extend(vertices.iter().copied()),
            WallShape::Box { min, max, .. } | WallShape::Block { min, max } => {
                pts.push(*min);
                pts.push(*max);
            }
            WallShape::Cylinder {
                start, end, radius, ..
            } => {
                for e in [start, end] {
                    pts.push(e - Vector3::repeat(*radius));
                    pts.push(e + Vector3::repeat(*radius));
                }
            }
            WallShape::Plane { point, .. } => pts.push(*point),
            WallShape::Spheres { .. } => {}
        }
        for p in pts {
            grow([p.x, p.y, p.z], 0.0);
        }
    }
    // A margin of 5 % of the largest extent, so planes on the boundary are drawn.
    let ext = (0..3).map(|a| hi[a] - lo[a]).fold(0.0f64, f64::max);
    let m = if ext.is_finite() && ext > 0.0 {
        0.05 * ext
    } else {
        1.0
    };
    let lo = lo.map(|v| if v.is_finite() { v - m } else { -m });
    let hi = hi.map(|v| if v.is_finite() { v + m } else { m });
    let arr = |v: &Vector3<f64>| [v.x, v.y, v.z];
    let mut out = Vec::new();
    for (i, w) in case.dem.walls.iter().enumerate() {
        let wall = i as u32;
        let mut push = |vertices: Vec<[f64; 3]>| out.push(WallPolygon { wall, vertices });
        match &w.shape {
            WallShape::Plane { point, normal } => {
                if let Some(v) = plane_polygon(arr(point), arr(normal), lo, hi) {
                    push(v);
                }
            }
            WallShape::Facet { vertices, .. } => push(vertices.iter().map(arr).collect()),
            WallShape::Box { min, max, open } => {
                for (f, v) in BoxFace::ALL.iter().zip(box_polygons(arr(min), arr(max))) {
                    if !open.contains(f) {
                        push(v);
                    }
                }
            }
            WallShape::Block { min, max } => {
                for v in box_polygons(arr(min), arr(max)) {
                    push(v);
                }
            }
            WallShape::Cylinder {
                start,
                end,
                radius,
                cap_start,
                cap_end,
            } => {
                let axis = end - start;
                let Some(u) = axis.try_normalize(0.0) else {
                    continue;
                };
                let t = if u.x.abs() < 0.9 {
                    Vector3::x()
                } else {
                    Vector3::y()
                };
                let e1 = u.cross(&t).normalize();
                let e2 = u.cross(&e1);
                let ring = |c: &Vector3<f64>| -> Vec<Vector3<f64>> {
                    (0..CYLINDER_SIDES)
                        .map(|k| {
                            let a = std::f64::consts::TAU * k as f64 / CYLINDER_SIDES as f64;
                            c + (e1 * a.cos() + e2 * a.sin()) * *radius
                        })
                        .collect()
                };
                let (r0, r1) = (ring(start), ring(end));
                for k in 0..CYLINDER_SIDES {
                    let l = (k + 1) % CYLINDER_SIDES;
                    push(vec![arr(&r0[k]), arr(&r0[l]), arr(&r1[l]), arr(&r1[k])]);
                }
                if *cap_start {
                    push(r0.iter().rev().map(arr).collect());
                }
                if *cap_end {
                    push(r1.iter().map(arr).collect());
                }
            }
            WallShape::Spheres { .. } => {}
        }
    }
    out
}
