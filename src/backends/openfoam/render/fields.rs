//! Values in OpenFOAM syntax: scalars, vectors, `internalField` values, and the boundary
//! entries of one side in the `0/` files.

use std::fmt::Write as _;

use nalgebra::Vector3;

use super::{CellValues, FoamPatch, PressureBc, VelocityBc};

pub fn foam_scalar(v: f64) -> String {
    format!("{v:e}")
}

/// Vector in OpenFOAM syntax.
pub fn foam_vector(v: &Vector3<f64>) -> String {
    format!("({:e} {:e} {:e})", v.x, v.y, v.z)
}

/// `internalField` value of a scalar field.
pub fn scalar_field(v: &CellValues<f64>) -> String {
    match v {
        CellValues::Uniform(x) => format!("uniform {}", foam_scalar(*x)),
        CellValues::PerCell(xs) => {
            let mut s = format!("nonuniform List<scalar> {}\n(\n", xs.len());
            for x in xs {
                let _ = writeln!(s, "{x:e}");
            }
            s.push(')');
            s
        }
    }
}

/// `internalField` value of a vector field.
pub fn vector_field(v: &CellValues<Vector3<f64>>) -> String {
    match v {
        CellValues::Uniform(x) => format!("uniform {}", foam_vector(x)),
        CellValues::PerCell(xs) => {
            let mut s = format!("nonuniform List<vector> {}\n(\n", xs.len());
            for x in xs {
                s.push_str(&foam_vector(x));
                s.push('\n');
            }
            s.push(')');
            s
        }
    }
}

pub(super) fn scale_values(v: &CellValues<f64>, k: f64) -> CellValues<f64> {
    match v {
        CellValues::Uniform(x) => CellValues::Uniform(x * k),
        CellValues::PerCell(xs) => CellValues::PerCell(xs.iter().map(|x| x * k).collect()),
    }
}

/// The `U` entry of a superficial inlet following `schedule`: OpenFOAM's
/// `uniformFixedValue` with a `table` of (t, U_b) over the stage time (linear between the
/// points, clamped outside: the table's default `outOfBounds clamp`), n = 1 on the side as
/// for a fixed superficial inlet, so the flux is u*(t)·S.
pub(super) fn schedule_entry(schedule: &crate::cfd::inlet_schedule::InletSchedule) -> String {
    let mut s = String::from("type uniformFixedValue; uniformValue table (");
    for &[t, _] in &schedule.points {
        let v = schedule.vector_at(t);
        let _ = write!(
            s,
            " ({} {})",
            foam_scalar(t),
            foam_vector(&Vector3::new(v[0], v[1], v[2]))
        );
    }
    s.push_str(" );");
    s
}

/// Boundary-condition bodies of one side for (U, p, n and nOld, Ksl and Up) and the
/// blockMesh patch type.
pub(super) fn side_entries(
    patch: &FoamPatch,
    rho: f64,
) -> (&'static str, String, String, String, String) {
    const EMPTY: &str = "type empty;";
    const ZG: &str = "type zeroGradient;";
    let (kind, u, n) = match patch.u {
        VelocityBc::Empty => ("empty", EMPTY.to_string(), EMPTY.to_string()),
        VelocityBc::Wall => (
            "wall",
            "type fixedValue; value uniform (0 0 0);".to_string(),
            ZG.to_string(),
        ),
        VelocityBc::FixedValue(v) => (
            "patch",
            format!("type fixedValue; value uniform {};", foam_vector(&v)),
            ZG.to_string(),
        ),
        // u* is listed in transportProperties' superficialInlets, where the solver sets
        // U_b = u*/n_b every step with n_b the cell's n (zero gradient): flux u*·S.
        VelocityBc::SuperficialInlet(v) => (
            "patch",
            format!("type fixedValue; value uniform {};", foam_vector(&v)),
            ZG.to_string(),
        ),
        VelocityBc::ZeroGradient => ("patch", ZG.to_string(), ZG.to_string()),
        VelocityBc::Slip => ("patch", "type slip;".to_string(), ZG.to_string()),
    };
    let p = match patch.p {
        PressureBc::Empty => EMPTY.to_string(),
        PressureBc::ZeroGradient => ZG.to_string(),
        PressureBc::FixedValue(pa) => {
            format!("type fixedValue; value uniform {};", foam_scalar(pa / rho))
        }
    };
    let other = if kind == "empty" { EMPTY } else { ZG }.to_string();
    (kind, u, p, n, other)
}
