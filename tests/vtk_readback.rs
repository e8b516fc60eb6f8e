//! The ParaView files read back with VTK itself (Debian's python3-vtk9 under
//! /usr/bin/python3, installed by scripts/install-externals.sh): particle and fluid time
//! series with known values, several frames, several particle counts and meshes (3×4×5 so
//! that an axis-order mistake shows), the walls, and a frame with no particles.
//!
//! Checked against what was written: the frames and their times in each `.pvd`, point
//! coordinates, every array's name, type, component count and values in component order,
//! the active scalars/vectors, one vertex cell per particle, the grid's node coordinates
//! and the cell order (the value VTK gives each cell, located by the bounds VTK computes
//! for it, is the value the project put in the cell i + nx·(j + ny·k) with those bounds).
//!
//! Tolerance: none. Every value is written as a binary Float64 (or integer) and VTK hands
//! back the very double; the reader script prints the bit pattern, compared exactly.
//! Without Python VTK the test is skipped with a loud message, and fails when CI=true.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;
use yadefoam::output::vtk::{
    box_polygons, plane_polygon, write_particles, write_walls, FluidFrame, FluidGrid, FluidSeries,
    ParticleFrame, ParticleSeries, WallPolygon,
};

const PYTHON: &str = "/usr/bin/python3";

fn python_vtk() -> bool {
    common::externals_available(
        "Python VTK (Debian python3-vtk9 for /usr/bin/python3)",
        || {
            let out = Command::new(PYTHON)
                .args(["-c", "import vtk"])
                .output()
                .map_err(|e| format!("{PYTHON}: {e}"))?;
            if out.status.success() {
                Ok(())
            } else {
                Err(String::from_utf8_lossy(&out.stderr)
                    .lines()
                    .last()
                    .unwrap_or("import vtk failed")
                    .to_string())
            }
        },
    )
}

/// What VTK read from `files`, keyed by path.
fn read_back(files: &[PathBuf]) -> BTreeMap<String, Value> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/vtk_readback/read_back.py");
    let out = Command::new(PYTHON)
        .arg(&script)
        .args(files)
        .output()
        .expect("run the VTK reader script");
    assert!(
        out.status.success(),
        "{} failed:\n{}",
        script.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON from the reader script")
}

fn bits(v: &Value) -> Vec<u64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect()
}

fn f64_bits(values: impl IntoIterator<Item = f64>) -> Vec<u64> {
    values.into_iter().map(f64::to_bits).collect()
}

/// The doubles VTK holds (`got`, bit patterns) are exactly `expected`; on a mismatch the
/// message names the first differing entry and both values.
fn assert_same_f64(got: &Value, expected: impl IntoIterator<Item = f64>, what: &str) {
    let got = bits(got);
    let expected = f64_bits(expected);
    assert_eq!(got.len(), expected.len(), "{what}: number of values");
    if let Some(i) = got.iter().zip(&expected).position(|(g, e)| g != e) {
        panic!(
            "{what}: entry {i} is {:e} in the file as VTK reads it, {:e} was written \
             ({} of {} entries differ)",
            f64::from_bits(got[i]),
            f64::from_bits(expected[i]),
            got.iter().zip(&expected).filter(|(g, e)| g != e).count(),
            got.len()
        );
    }
}

/// One array as VTK read it: its type name, component count and values.
fn vtk_array<'a>(attrs: &'a Value, name: &str, what: &str) -> (&'a str, u64, &'a Value) {
    let a = &attrs["arrays"][name];
    assert!(a.is_object(), "{what}: no array `{name}` in {attrs}");
    (
        a["type"].as_str().unwrap(),
        a["components"].as_u64().unwrap(),
        &a["values"],
    )
}

fn assert_f64_array(attrs: &Value, name: &str, comps: u64, expected: &[f64], what: &str) {
    let (ty, k, values) = vtk_array(attrs, name, what);
    assert_eq!((ty, k), ("double", comps), "{what}: `{name}` type");
    assert_same_f64(
        values,
        expected.iter().copied(),
        &format!("{what}: `{name}`"),
    );
}

fn flat(v: &[[f64; 3]]) -> Vec<f64> {
    v.iter().flatten().copied().collect()
}

/// Particle arrays owned by the test; nalgebra vectors as the DEM state holds them.
struct Particles {
    position: Vec<Vector3<f64>>,
    velocity: Vec<Vector3<f64>>,
    angular_velocity: Vec<Vector3<f64>>,
    fluid_force: Vec<Vector3<f64>>,
    radius: Vec<f64>,
    contact_force: Vec<f64>,
    tag: Vec<u32>,
    fixed: Vec<bool>,
}

impl Particles {
    fn random(n: usize, rng: &mut ChaCha8Rng) -> Self {
        let mut v = || -> Vec<Vector3<f64>> {
            (0..n)
                .map(|_| Vector3::new(rng.gen_range(-1.0..1.0), rng.gen(), rng.gen::<f64>() * 1e-3))
                .collect()
        };
        let (position, velocity, angular_velocity, fluid_force) = (v(), v(), v(), v());
        Particles {
            position,
            velocity,
            angular_velocity,
            fluid_force,
            radius: (0..n).map(|_| rng.gen_range(1e-3..1e-2)).collect(),
            contact_force: (0..n).map(|_| rng.gen_range(0.0..50.0)).collect(),
            tag: (0..n).map(|_| rng.gen_range(0..5)).collect(),
            fixed: (0..n).map(|_| rng.gen_bool(0.3)).collect(),
        }
    }

    /// The frame, with the vectors cast (not copied) to `[f64; 3]` as the run loop will.
    fn frame(&self, with_fixed: bool) -> ParticleFrame<'_> {
        ParticleFrame {
            positions: bytemuck::cast_slice(&self.position),
            radii: &self.radius,
            velocities: bytemuck::cast_slice(&self.velocity),
            angular_velocities: bytemuck::cast_slice(&self.angular_velocity),
            fluid_forces: bytemuck::cast_slice(&self.fluid_force),
            contact_forces: &self.contact_force,
            tags: &self.tag,
            fixed: with_fixed.then_some(&self.fixed[..]),
        }
    }
}

fn check_particles(data: &Value, p: &Particles, with_fixed: bool, what: &str) {
    let n = p.radius.len();
    assert_eq!(data["class"], "vtkPolyData", "{what}");
    assert_eq!(data["n_points"].as_u64(), Some(n as u64), "{what}");
    if n > 0 {
        let pos: Vec<f64> = p.position.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
        assert_eq!(data["points"]["type"], "double", "{what}: points");
        assert_same_f64(&data["points"]["values"], pos, &format!("{what}: points"));
    }
    // One vertex cell per particle, in particle order.
    let verts: Vec<Vec<u64>> = data["verts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            c.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_u64().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(
        verts,
        (0..n as u64).map(|i| vec![i]).collect::<Vec<_>>(),
        "{what}: verts"
    );
    let pd = &data["point_data"];
    let v3 = |v: &[Vector3<f64>]| -> Vec<f64> { v.iter().flat_map(|v| [v.x, v.y, v.z]).collect() };
    assert_f64_array(pd, "radius", 1, &p.radius, what);
    assert_f64_array(pd, "velocity", 3, &v3(&p.velocity), what);
    assert_f64_array(pd, "angular_velocity", 3, &v3(&p.angular_velocity), what);
    assert_f64_array(pd, "fluid_force", 3, &v3(&p.fluid_force), what);
    assert_f64_array(pd, "contact_force", 1, &p.contact_force, what);
    let (ty, k, tags) = vtk_array(pd, "tag", what);
    assert_eq!((ty, k), ("unsigned int", 1), "{what}: tag");
    assert_eq!(
        bits(tags),
        p.tag.iter().map(|&t| t as u64).collect::<Vec<_>>(),
        "{what}: tag"
    );
    if with_fixed {
        let (ty, k, fixed) = vtk_array(pd, "fixed", what);
        assert_eq!((ty, k), ("unsigned char", 1), "{what}: fixed");
        assert_eq!(
            bits(fixed),
            p.fixed.iter().map(|&f| f as u64).collect::<Vec<_>>(),
            "{what}"
        );
    } else {
        assert!(
            pd["arrays"].get("fixed").is_none(),
            "{what}: no `fixed` without flags"
        );
    }
    let expected_arrays = 6 + usize::from(with_fixed);
    assert_eq!(
        pd["arrays"].as_object().unwrap().len(),
        expected_arrays,
        "{what}: {pd}"
    );
    assert_eq!(pd["active_scalars"], "radius", "{what}");
    assert_eq!(pd["active_vectors"], "velocity", "{what}");
    assert_eq!(
        data["n_cells"].as_u64(),
        Some(n as u64),
        "{what}: only vertex cells"
    );
}

/// The (times, frame data) of a `.pvd` as read back, checking the listed file names.
fn frames<'a>(pvd: &'a Value, name: &str, ext: &str) -> Vec<(f64, &'a Value)> {
    pvd["frames"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .map(|(k, f)| {
            assert_eq!(f["file"], format!("{name}/{name}_{k:06}.{ext}"));
            (f64::from_bits(f["time"].as_u64().unwrap()), &f["data"])
        })
        .collect()
}

#[test]
fn particle_series_read_back_by_vtk() {
    if !python_vtk() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    // Counts as a user would meet them: one sphere, a short column, a packing.
    let counts = [1usize, 7, 500];
    // Times not representable in few decimal digits, to check the .pvd's exactness.
    let times = [
        0.0,
        1.0 / 3.0 * 1e-4,
        2.0 / 3.0 * 1e-4,
        1e-4 + f64::EPSILON * 1e-4,
    ];
    let mut written: Vec<(String, bool, Vec<Particles>)> = Vec::new();
    for (s, &n) in counts.iter().enumerate() {
        let stage = format!("stage{s}");
        let with_fixed = s % 2 == 0;
        let mut series = ParticleSeries::create(dir.path(), Some(&stage)).unwrap();
        let mut frames_written = Vec::new();
        for t in &times {
            let p = Particles::random(n, &mut rng);
            series.write(*t, &p.frame(with_fixed)).unwrap();
            frames_written.push(p);
        }
        let summary = series.finish();
        assert_eq!(summary.frames, times.len());
        assert_eq!(
            summary.pvd,
            dir.path().join(format!("{stage}_particles.pvd"))
        );
        written.push((stage, with_fixed, frames_written));
    }
    let pvds: Vec<PathBuf> = written
        .iter()
        .map(|(stage, ..)| dir.path().join(format!("{stage}_particles.pvd")))
        .collect();
    let read = read_back(&pvds);
    for ((stage, with_fixed, ps), pvd) in written.iter().zip(&pvds) {
        let got = frames(
            &read[pvd.to_str().unwrap()],
            &format!("{stage}_particles"),
            "vtp",
        );
        assert_eq!(got.len(), times.len(), "{stage}: frames in the .pvd");
        for (k, ((t, data), p)) in got.iter().zip(ps).enumerate() {
            assert_eq!(
                t.to_bits(),
                times[k].to_bits(),
                "{stage} frame {k}: time {t:e} read, {:e} written",
                times[k]
            );
            check_particles(data, p, *with_fixed, &format!("{stage} frame {k}"));
        }
    }
}

#[test]
fn empty_particle_frame_and_walls_read_back_by_vtk() {
    if !python_vtk() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let empty = Particles::random(0, &mut ChaCha8Rng::seed_from_u64(1));
    let p0 = dir.path().join("empty.vtp");
    write_particles(&p0, &empty.frame(true)).unwrap();

    // A column's walls: the floor plane clipped to the scene box, an oblique plane, a box.
    let (lo, hi) = ([-0.1, -0.2, 0.0], [0.1, 0.2, 1.0]);
    let mut polygons = vec![
        WallPolygon {
            wall: 0,
            vertices: plane_polygon([0.0; 3], [0.0, 0.0, 1.0], lo, hi).unwrap(),
        },
        WallPolygon {
            wall: 1,
            vertices: plane_polygon([0.0, 0.0, 0.5], [1.0, 2.0, 3.0], lo, hi).unwrap(),
        },
    ];
    for f in box_polygons([0.2, 0.2, 0.2], [0.3, 0.4, 0.5]) {
        polygons.push(WallPolygon {
            wall: 2,
            vertices: f,
        });
    }
    let pw = dir.path().join("walls.vtp");
    write_walls(&pw, &polygons).unwrap();

    let read = read_back(&[p0.clone(), pw.clone()]);
    check_particles(&read[p0.to_str().unwrap()], &empty, true, "empty frame");

    let w = &read[pw.to_str().unwrap()];
    assert_eq!(w["class"], "vtkPolyData");
    let all: Vec<f64> = polygons.iter().flat_map(|p| flat(&p.vertices)).collect();
    assert_same_f64(&w["points"]["values"], all, "wall vertices");
    let mut next = 0u64;
    let expected_polys: Vec<Vec<u64>> = polygons
        .iter()
        .map(|p| {
            let ids = (next..next + p.vertices.len() as u64).collect();
            next += p.vertices.len() as u64;
            ids
        })
        .collect();
    let polys: Vec<Vec<u64>> = w["polys"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            c.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_u64().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(
        polys, expected_polys,
        "one polygon per wall face, vertices in order"
    );
    let (ty, _, walls) = vtk_array(&w["cell_data"], "wall", "walls");
    assert_eq!(ty, "unsigned int");
    assert_eq!(
        bits(walls),
        polygons.iter().map(|p| p.wall as u64).collect::<Vec<_>>()
    );
}

/// Fluid fields owned by the test, as the fluid solver holds them.
struct Fluid {
    porosity: Vec<f64>,
    velocity: Vec<Vector3<f64>>,
    pressure: Vec<f64>,
    beta: Vec<f64>,
}

impl Fluid {
    fn random(n: usize, rng: &mut ChaCha8Rng) -> Self {
        Fluid {
            porosity: (0..n).map(|_| rng.gen_range(0.35..1.0)).collect(),
            velocity: (0..n)
                .map(|_| Vector3::new(rng.gen_range(-1e-3..1e-3), rng.gen(), -rng.gen::<f64>()))
                .collect(),
            pressure: (0..n).map(|_| rng.gen_range(-50.0..900.0)).collect(),
            beta: (0..n).map(|_| rng.gen_range(0.0..1e6)).collect(),
        }
    }

    fn frame(&self) -> FluidFrame<'_> {
        FluidFrame {
            porosity: &self.porosity,
            velocity: bytemuck::cast_slice(&self.velocity),
            pressure: &self.pressure,
            beta: &self.beta,
        }
    }
}

fn check_fluid(data: &Value, grid: &FluidGrid, f: &Fluid, what: &str) {
    let [nx, ny, nz] = grid.cells();
    assert_eq!(data["class"], "vtkRectilinearGrid", "{what}");
    let dims: Vec<u64> = data["dims"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_u64().unwrap())
        .collect();
    assert_eq!(
        dims,
        [nx + 1, ny + 1, nz + 1].map(|d| d as u64),
        "{what}: point dims"
    );
    for a in 0..3 {
        assert_eq!(data["coords"][a]["type"], "double", "{what}");
        assert_same_f64(
            &data["coords"][a]["values"],
            grid.nodes(a).iter().copied(),
            &format!("{what}: node coordinates along axis {a}"),
        );
    }
    assert_eq!(
        data["n_cells"].as_u64(),
        Some(grid.n_cells() as u64),
        "{what}"
    );
    // Where VTK puts each of its cells, as (i, j, k) of the project's grid.
    let bounds = data["cell_bounds"].as_array().unwrap();
    let locate = |axis: usize, lo: u64, hi: u64| -> usize {
        let nodes = grid.nodes(axis);
        let i = nodes
            .iter()
            .position(|x| x.to_bits() == lo)
            .expect("cell bound on a node");
        assert_eq!(nodes[i + 1].to_bits(), hi, "{what}: one cell wide");
        i
    };
    let project_index: Vec<usize> = bounds
        .iter()
        .map(|b| {
            let b = bits(b);
            let (i, j, k) = (
                locate(0, b[0], b[1]),
                locate(1, b[2], b[3]),
                locate(2, b[4], b[5]),
            );
            i + nx * (j + ny * k)
        })
        .collect();
    // The order itself must be the project's: VTK cell c is project cell c.
    assert_eq!(
        project_index,
        (0..grid.n_cells()).collect::<Vec<_>>(),
        "{what}: cell order"
    );
    // And each cell's values are those written for the project cell at that place.
    let cd = &data["cell_data"];
    let at = |v: &[f64]| -> Vec<f64> { project_index.iter().map(|&c| v[c]).collect() };
    let at3 = |v: &[[f64; 3]]| -> Vec<f64> { project_index.iter().flat_map(|&c| v[c]).collect() };
    let u: Vec<[f64; 3]> = f.velocity.iter().map(|v| [v.x, v.y, v.z]).collect();
    let nu: Vec<[f64; 3]> = f
        .porosity
        .iter()
        .zip(&u)
        .map(|(n, u)| u.map(|c| n * c))
        .collect();
    assert_f64_array(cd, "porosity", 1, &at(&f.porosity), what);
    assert_f64_array(cd, "U", 3, &at3(&u), what);
    assert_f64_array(cd, "p", 1, &at(&f.pressure), what);
    assert_f64_array(cd, "beta", 1, &at(&f.beta), what);
    // n·U is computed by the writer; the same product in f64 here, so exact.
    assert_f64_array(cd, "superficial_velocity", 3, &at3(&nu), what);
    assert_eq!(cd["arrays"].as_object().unwrap().len(), 5, "{what}: {cd}");
    assert_eq!(cd["active_scalars"], "p", "{what}");
    assert_eq!(cd["active_vectors"], "U", "{what}");
    assert!(
        data["point_data"]["arrays"].as_object().unwrap().is_empty(),
        "{what}"
    );
}

#[test]
fn fluid_series_read_back_by_vtk() {
    if !python_vtk() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let grids = [
        // 3×4×5: every axis a different length, so a transposition shows.
        (
            "box",
            FluidGrid::uniform([0.1, -0.2, 0.3], [0.01, 0.02, 0.03], [3, 4, 5]).unwrap(),
        ),
        // A 1D column as one-cell-thick 3D (the upward-seepage mesh).
        (
            "column",
            FluidGrid::uniform([0.0; 3], [0.0125, 0.0125, 0.0025], [1, 1, 52]).unwrap(),
        ),
        // A graded mesh, and a 2D one.
        (
            "graded",
            FluidGrid::from_nodes([
                vec![0.0, 0.1, 0.15, 0.175],
                vec![-1.0, 1.0],
                vec![0.0, 0.001, 0.003, 0.007, 0.015, 0.031],
            ])
            .unwrap(),
        ),
        (
            "plane",
            FluidGrid::uniform([0.0; 3], [0.05, 0.05, 0.1], [6, 5, 1]).unwrap(),
        ),
    ];
    let times = [1e-3, 2e-3, 3.5e-3];
    let mut written = Vec::new();
    for (stage, grid) in &grids {
        let mut series = FluidSeries::create(dir.path(), Some(stage), grid.clone()).unwrap();
        let mut fs = Vec::new();
        for t in &times {
            let f = Fluid::random(grid.n_cells(), &mut rng);
            series.write(*t, &f.frame()).unwrap();
            fs.push(f);
        }
        written.push(fs);
    }
    let pvds: Vec<PathBuf> = grids
        .iter()
        .map(|(stage, _)| dir.path().join(format!("{stage}_fluid.pvd")))
        .collect();
    let read = read_back(&pvds);
    for (((stage, grid), fs), pvd) in grids.iter().zip(&written).zip(&pvds) {
        let got = frames(
            &read[pvd.to_str().unwrap()],
            &format!("{stage}_fluid"),
            "vtr",
        );
        assert_eq!(got.len(), times.len(), "{stage}: frames in the .pvd");
        for (k, ((t, data), f)) in got.iter().zip(fs).enumerate() {
            assert_eq!(
                t.to_bits(),
                times[k].to_bits(),
                "{stage} frame {k}: time {t:e} read, {:e} written",
                times[k]
            );
            check_fluid(data, grid, f, &format!("{stage} frame {k}"));
        }
    }
}

/// Values of a float array of a read-back data set.
fn f64_values(attrs: &Value, name: &str, what: &str) -> Vec<f64> {
    attrs["arrays"][name]["values"]
        .as_array()
        .unwrap_or_else(|| panic!("{what}: no array `{name}` in {attrs:#}"))
        .iter()
        .map(|v| f64::from_bits(v.as_u64().unwrap()))
        .collect()
}

/// The `vtk` observer of a coupled run (the 2D packed bed, shortened) on native/native:
/// both stages write particle and fluid streams and the walls, the frames follow the
/// interval, and what VTK reads agrees with the physics and with the run's CSV outputs.
#[test]
fn vtk_observer_of_a_native_coupled_run_reads_back() {
    if !python_vtk() {
        return;
    }
    coupled_vtk("native", "native");
}

/// The same on YADE/OpenFOAM: the observer sees the engines only through their seams.
#[test]
fn vtk_observer_of_a_yade_openfoam_coupled_run_reads_back() {
    if !python_vtk() || !common::yade_and_openfoam() {
        return;
    }
    coupled_vtk("yade", "openfoam");
}

fn coupled_vtk(dem: &str, cfd: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap();
    let mut text = std::fs::read_to_string(root.join("reference/packed_bed_2d/case.toml")).unwrap();
    text.push_str(
        "\n[observe.vtk_settle]\nkind = \"vtk\"\nstage = \"settle\"\ninterval = 40\n\
         \n[observe.vtk]\ninterval = 7\n",
    );
    let case = tmp.path().join("case.toml");
    std::fs::write(&case, text).unwrap();
    let out = tmp.path().join("run");
    let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .current_dir(root)
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .args(["--dem", dem, "--cfd", cfd])
        .args([
            "--set",
            "settle.tolerance=1e-3",
            "--set",
            "run.duration=0.002",
        ])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{dem}/{cfd} run failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let dt_fluid = summary["results"]["dt_fluid_s"].as_f64().unwrap();
    let loading_steps = (0.002 / dt_fluid).round() as usize;
    let pvds: Vec<PathBuf> = [
        "settle_particles.pvd",
        "settle_fluid.pvd",
        "run_particles.pvd",
        "run_fluid.pvd",
        "walls.vtp",
    ]
    .iter()
    .map(|f| out.join(f))
    .collect();
    let read = read_back(&pvds);
    let get = |f: &str| &read[out.join(f).to_str().unwrap()];
    let settle_p = frames(get("settle_particles.pvd"), "settle_particles", "vtp");
    let settle_f = frames(get("settle_fluid.pvd"), "settle_fluid", "vtr");
    let run_p = frames(get("run_particles.pvd"), "run_particles", "vtp");
    let run_f = frames(get("run_fluid.pvd"), "run_fluid", "vtr");
    // Frames at the start, every 7th step and at the end of the loading stage.
    let expected = 1 + loading_steps / 7 + usize::from(loading_steps % 7 != 0);
    assert_eq!(run_p.len(), expected, "{loading_steps} loading steps");
    assert_eq!(run_f.len(), expected);
    assert!(settle_p.len() >= 2 && settle_p.len() == settle_f.len());
    // One clock through both stages: DEM time, increasing, the run after the settling.
    let times: Vec<f64> = settle_p.iter().chain(&run_p).map(|f| f.0).collect();
    for w in times.windows(2) {
        assert!(w[1] >= w[0], "times {w:?}");
    }
    let (t_end, _) = run_p.last().unwrap();
    let t_run0 = run_p[0].0;
    assert!(
        ((t_end - t_run0) - loading_steps as f64 * dt_fluid).abs() < 1e-9,
        "run frames span {} s",
        t_end - t_run0
    );
    assert_eq!(
        summary["results"]["vtk"]["frames"].as_u64(),
        Some(expected as u64),
        "{:#}",
        summary["results"]
    );

    // Settled bed: each particle rests, so the resultant of its contact forces balances
    // its weight and the fluid force on it. Settling stops at R = max|F_unbal|/max|F_contact|
    // < 1e-3; the largest contact force (bottom row) is about 12 weights, so a particle's
    // unbalance is below ~1.2 % of its weight; tangential contact forces and the dashpots
    // (in the unbalanced force, not in `contact_force`) add to it. 3 % bounds both.
    let (_, last) = settle_p.last().unwrap();
    let pd = &last["point_data"];
    let radius = f64_values(pd, "radius", "settle");
    let contact = f64_values(pd, "contact_force", "settle");
    let fluid = f64_values(pd, "fluid_force", "settle");
    assert_eq!(radius.len(), 240);
    let weight = 2650.0 * 4.0 / 3.0 * std::f64::consts::PI * 5e-4f64.powi(3) * 9.80665;
    for i in 0..240 {
        assert_eq!(radius[i], 5e-4);
        let fz = fluid[3 * i + 2];
        let net = (weight - fz).abs();
        assert!(
            (contact[i] - net).abs() < 0.03 * weight,
            "particle {i}: contact resultant {:.4e} N, weight less fluid force {net:.4e} N",
            contact[i]
        );
    }
    // The porosity of the last settling frame is the settling porosity profile.
    let (_, fl) = settle_f.last().unwrap();
    let porosity = f64_values(&fl["cell_data"], "porosity", "settle fluid");
    assert_eq!(porosity.len(), 80);
    let mut r = csv::Reader::from_path(out.join("porosity_profile.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let col = header.len() - 1;
    let profile: Vec<f64> = r
        .records()
        .map(|x| x.unwrap()[col].parse::<f64>().unwrap())
        .collect();
    assert_eq!(profile.len(), 8, "{header:?}");
    // The profile line stands at the mesh centre, x = 10 mm: between cells 4 and 5 of 10;
    // a centre-binned lattice has the same porosity in both.
    for (k, n) in profile.iter().enumerate() {
        let a = porosity[10 * k + 4];
        let b = porosity[10 * k + 5];
        assert!(
            (a - n).abs() < 1e-9 || (b - n).abs() < 1e-9 || ((a + b) / 2.0 - n).abs() < 1e-9,
            "row {k}: profile {n}, cells {a} {b}"
        );
    }
    // Three planes drawn, each with its wall index.
    let walls = get("walls.vtp");
    let ids: Vec<u64> = walls["cell_data"]["arrays"]["wall"]["values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(ids, [0, 1, 2]);
}

/// The `vtk` observer of a DEM-only run (the free-fall sphere on a block): the particle
/// stream follows the trajectory output frame by frame, and the block is drawn as six
/// faces.
#[test]
fn vtk_observer_of_a_dem_run_follows_the_trajectory() {
    if !python_vtk() {
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap();
    let mut text = std::fs::read_to_string(root.join("reference/free_fall/case.toml")).unwrap();
    text.push_str("\n[observe.vtk]\ninterval = 50\n");
    let case = tmp.path().join("case.toml");
    std::fs::write(&case, text).unwrap();
    let out = tmp.path().join("run");
    let o = Command::new(env!("CARGO_BIN_EXE_yadefoam"))
        .current_dir(root)
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "run failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let read = read_back(&[out.join("run_particles.pvd"), out.join("walls.vtp")]);
    let pvd = &read[out.join("run_particles.pvd").to_str().unwrap()];
    let got = frames(pvd, "run_particles", "vtp");
    let mut r = csv::Reader::from_path(out.join("trajectory.csv")).unwrap();
    let rows: Vec<(f64, f64)> = r
        .records()
        .map(|x| {
            let x = x.unwrap();
            (x[0].parse().unwrap(), x[1].parse().unwrap())
        })
        .collect();
    // Rows: the start and every step; frames: the start, every 50th row, and the end.
    let steps = rows.len() - 1;
    assert_eq!(got.len(), 1 + steps / 50 + usize::from(steps % 50 != 0));
    for (k, (t, data)) in got.iter().enumerate() {
        let row = if k * 50 <= steps { k * 50 } else { steps };
        let (t_row, z_row) = rows[row];
        // The CSV holds shortest round-trip decimals: equal to the double.
        assert!((t - t_row).abs() < 1e-12, "frame {k}: t {t} vs row {t_row}");
        let z = f64::from_bits(data["points"]["values"][2].as_u64().unwrap());
        assert_eq!(z, z_row, "frame {k}");
    }
    let walls = &read[out.join("walls.vtp").to_str().unwrap()];
    let ids = walls["cell_data"]["arrays"]["wall"]["values"]
        .as_array()
        .unwrap();
    assert_eq!(ids.len(), 6, "a block: six faces");
}
