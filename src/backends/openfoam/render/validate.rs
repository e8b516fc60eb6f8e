//! Validation of a [`FoamCase`]: every error names the offending item.

use super::parts::baffle_patch;
use super::{
    ArtificialViscosity, CellValues, FoamCase, PressureBc, RenderError, VelocityBc, WriteControl,
};
use crate::cfd::BoxFace;

impl FoamCase {
    /// Checks the case; every error names the offending item.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::Invalid(m));
        for a in 0..3 {
            if self.layout.dims[a] < 1 {
                return bad(format!("mesh dims[{a}] = 0"));
            }
            if !(self.layout.spacing[a] > 0.0 && self.layout.spacing[a].is_finite()) {
                return bad(format!("mesh spacing[{a}] = {}", self.layout.spacing[a]));
            }
            if !self.layout.origin[a].is_finite() {
                return bad(format!("mesh origin[{a}] is not finite"));
            }
        }
        for (name, v) in [("density", self.density), ("viscosity", self.viscosity)] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(format!("fluid {name} = {v}, must be > 0"));
            }
        }
        if !(self.dt > 0.0 && self.dt.is_finite()) {
            return bad(format!("dt = {}, must be > 0", self.dt));
        }
        if !(self.end_time >= 0.0 && self.end_time.is_finite()) {
            return bad(format!("end_time = {}, must be >= 0", self.end_time));
        }
        match self.write {
            WriteControl::TimeStep(0) => return bad("write interval of 0 steps".into()),
            WriteControl::RunTime(t) if !(t > 0.0 && t.is_finite()) => {
                return bad(format!("write interval {t} s, must be > 0"))
            }
            _ => {}
        }
        if !(1..=20).contains(&self.numerics.n_correctors) {
            return bad(format!(
                "n_correctors = {}, allowed 1..=20",
                self.numerics.n_correctors
            ));
        }
        match self.numerics.artificial_viscosity {
            ArtificialViscosity::ImplicitLaplacian { c, .. } if !(c >= 0.0 && c.is_finite()) => {
                return bad(format!("artificial viscosity c = {c}, must be >= 0"));
            }
            ArtificialViscosity::Explicit { l_squared }
                if !(l_squared >= 0.0 && l_squared.is_finite()) =>
            {
                return bad(format!(
                    "explicit artificial viscosity l² = {l_squared}, must be >= 0"
                ));
            }
            _ => {}
        }
        if !(self.max_velocity > 0.0) {
            return bad(format!("max_velocity = {}, must be > 0", self.max_velocity));
        }
        for (name, c) in [
            ("p", &self.numerics.solvers.p),
            ("U", &self.numerics.solvers.u),
        ] {
            if !(0.0..1.0).contains(&c.tolerance)
                || !(0.0..1.0).contains(&c.rel_tol)
                || c.max_iterations < 1
            {
                return bad(format!(
                    "{name} solver: tolerance and rel_tol in [0, 1), max_iterations >= 1"
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.spin_wait) {
            return bad(format!(
                "spin_wait = {}, must be in [0, 1] s",
                self.spin_wait
            ));
        }
        let axis = self.decompose_axis();
        if self.procs == 0 || self.procs > self.layout.dims[axis] {
            return bad(format!(
                "{} solver ranks for a mesh of {:?} cells: 1 to {} (the cells along the \
                 axis with the most)",
                self.procs, self.layout.dims, self.layout.dims[axis]
            ));
        }
        if self.log_interval == 0 {
            return bad("log_interval = 0, must be >= 1".into());
        }
        for (side, patch) in BoxFace::ALL.iter().zip(&self.patches) {
            let axis = side.axis();
            let empty_u = patch.u == VelocityBc::Empty;
            let empty_p = patch.p == PressureBc::Empty;
            if empty_u != empty_p {
                return bad(format!("{side}: U and p must both be empty or both not"));
            }
            if empty_u && self.layout.dims[axis] != 1 {
                return bad(format!(
                    "{side}: empty side needs one cell along that axis, the mesh has {}",
                    self.layout.dims[axis]
                ));
            }
            let vals: Vec<f64> = match patch.u {
                VelocityBc::FixedValue(v) | VelocityBc::SuperficialInlet(v) => {
                    v.iter().copied().collect()
                }
                _ => vec![],
            };
            let p = match patch.p {
                PressureBc::FixedValue(p) => vec![p],
                _ => vec![],
            };
            if vals.iter().chain(&p).any(|v| !v.is_finite()) {
                return bad(format!("{side}: non-finite boundary value"));
            }
        }
        for side in BoxFace::ALL.into_iter().filter(|s| !s.is_high()) {
            let other = side.opposite();
            let lo = self.patches[side.index()].u == VelocityBc::Empty;
            let hi = self.patches[other.index()].u == VelocityBc::Empty;
            if lo != hi {
                return bad(format!("{side} and {other} must both be empty or both not"));
            }
        }
        if let Some(s) = &self.inlet_schedule {
            if !matches!(
                self.patches[s.face.index()].u,
                VelocityBc::SuperficialInlet(_)
            ) {
                return bad(format!(
                    "{}: an inlet time table needs a superficial inlet on its side",
                    s.face
                ));
            }
            if s.points.is_empty() || s.points.iter().flatten().any(|v| !v.is_finite()) {
                return bad(format!(
                    "{}: the inlet time table is empty or not finite",
                    s.face
                ));
            }
        }
        self.validate_parts_and_baffles()?;
        let n = self.n_cells();
        let init = &self.initial;
        check_len("velocity", &init.velocity, n)?;
        check_len("pressure", &init.pressure, n)?;
        check_len("porosity", &init.porosity, n)?;
        check_len("porosity_old", &init.porosity_old, n)?;
        check_len("ksl", &init.ksl, n)?;
        check_len("particle_velocity", &init.particle_velocity, n)?;
        for (name, f) in [
            ("porosity", &init.porosity),
            ("porosity_old", &init.porosity_old),
        ] {
            if values(f).any(|&v| !(v > 0.0 && v <= 1.0)) {
                return bad(format!("initial {name} outside (0, 1]"));
            }
        }
        if values(&init.ksl).any(|&v| !(v >= 0.0 && v.is_finite())) {
            return bad("initial ksl must be finite and >= 0".into());
        }
        if values(&init.pressure).any(|v| !v.is_finite()) {
            return bad("initial pressure must be finite".into());
        }
        for (name, f) in [
            ("velocity", &init.velocity),
            ("particle_velocity", &init.particle_velocity),
        ] {
            if values(f).any(|v| !v.iter().all(|c| c.is_finite())) {
                return bad(format!("initial {name} must be finite"));
            }
        }
        Ok(())
    }

    fn validate_parts_and_baffles(&self) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::Invalid(m));
        let mut names: Vec<String> = BoxFace::ALL.iter().map(|s| s.to_string()).collect();
        for b in &self.baffles {
            if !is_foam_name(&b.name) {
                return bad(format!(
                    "baffle name `{}`: use letters, digits, `_`, `-`, `.`, starting with a letter",
                    b.name
                ));
            }
            for n in [baffle_patch(&b.name, 0), baffle_patch(&b.name, 1)] {
                if names.contains(&n) {
                    return bad(format!(
                        "baffle `{}`: patch name `{n}` is used twice",
                        b.name
                    ));
                }
                names.push(n);
            }
        }
        for part in &self.parts {
            if !is_foam_name(&part.name) {
                return bad(format!(
                    "part name `{}`: use letters, digits, `_`, `-`, `.`, starting with a letter",
                    part.name
                ));
            }
            if names.contains(&part.name) {
                return bad(format!("part name `{}` is used twice", part.name));
            }
            names.push(part.name.clone());
            if self.patches[part.side.index()].u == VelocityBc::Empty {
                return bad(format!("part `{}`: side {} is empty", part.name, part.side));
            }
            if part.bc.u == VelocityBc::Empty || part.bc.p == PressureBc::Empty {
                return bad(format!("part `{}` cannot be empty", part.name));
            }
            let vals = [part.from, part.to];
            if vals.iter().any(|v| !v.iter().all(|c| c.is_finite())) {
                return bad(format!("part `{}`: non-finite box", part.name));
            }
            if let PressureBc::FixedValue(p) = part.bc.p {
                if !p.is_finite() {
                    return bad(format!("part `{}`: non-finite pressure", part.name));
                }
            }
        }
        let grid = self.face_grid();
        for b in &self.baffles {
            if b.axis > 2 {
                return bad(format!("baffle `{}`: axis {} is not 0..3", b.name, b.axis));
            }
            if grid.interior_plane(b.axis, b.position).is_none() {
                return bad(format!(
                    "baffle `{}`: position {} is not an interior cell-face plane",
                    b.name, b.position
                ));
            }
        }
        for (b, n) in self.baffles.iter().zip(self.baffle_faces()) {
            if n == 0 {
                return bad(format!(
                    "baffle `{}` selects no internal face (faces of earlier baffles excluded)",
                    b.name
                ));
            }
        }
        Ok(())
    }
}

/// A patch name OpenFOAM reads as a plain word.
fn is_foam_name(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

fn values<T>(v: &CellValues<T>) -> Box<dyn Iterator<Item = &T> + '_> {
    match v {
        CellValues::Uniform(x) => Box::new(std::iter::once(x)),
        CellValues::PerCell(xs) => Box::new(xs.iter()),
    }
}

fn check_len<T>(name: &str, v: &CellValues<T>, n: usize) -> Result<(), RenderError> {
    match v {
        CellValues::PerCell(xs) if xs.len() != n => Err(RenderError::Invalid(format!(
            "initial {name} has {} values for {n} cells",
            xs.len()
        ))),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backends::openfoam::render::fixtures::{column, sections, sheet_pile, SHEET_PILE};
    use crate::backends::openfoam::render::FoamPatch;

    #[test]
    fn invalid_cases_are_rejected() {
        let mut c = column();
        c.patches[0] = FoamPatch::WALL; // xmin wall, xmax empty
        assert!(matches!(c.validate(), Err(RenderError::Invalid(m)) if m.contains("xmin")));
        let mut c = column();
        c.layout.dims = [2, 1, 52]; // empty sides need one cell across
        assert!(c.validate().is_err());
        let mut c = column();
        c.initial.porosity = CellValues::PerCell(vec![0.5; 51]);
        assert!(matches!(c.validate(), Err(RenderError::Invalid(m)) if m.contains("51")));
        let mut c = column();
        c.initial.porosity = CellValues::Uniform(0.0);
        assert!(c.validate().is_err());
        let mut c = column();
        c.dt = 0.0;
        assert!(c.validate().is_err());
        let mut c = column();
        c.patches[5].p = PressureBc::Empty;
        assert!(c.validate().is_err());
    }

    #[test]
    fn bad_parts_and_baffles_are_named() {
        let (_, _, mut c) = sections(SHEET_PILE);
        c.patches.zmax.as_mut().unwrap().parts[0].name = "k b".into();
        assert!(matches!(sheet_pile(&c), Err(RenderError::Invalid(m)) if m.contains("k b")));
        let (_, _, mut c) = sections(SHEET_PILE);
        c.patches.zmax.as_mut().unwrap().parts[0].name = "baffle0_slave".into();
        assert!(matches!(sheet_pile(&c), Err(RenderError::Invalid(m)) if m.contains("twice")));
        let (_, _, mut c) = sections(SHEET_PILE);
        c.baffles.push(c.baffles[0].clone());
        // The second baffle's faces all belong to the first.
        assert!(
            matches!(sheet_pile(&c), Err(RenderError::Invalid(m)) if m.contains("baffle1") && m.contains("no internal face"))
        );
        let (_, _, mut c) = sections(SHEET_PILE);
        c.baffles[0].position = 0.031;
        assert!(matches!(sheet_pile(&c), Err(RenderError::Invalid(m)) if m.contains("interior")));
    }
}
