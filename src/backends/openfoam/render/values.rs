//! The placeholder values of the `box` template for a [`FoamCase`]: mesh, time control,
//! coupling, schemes, solvers, fluid, and the internal and boundary values of the `0/` files.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::fields::{
    foam_scalar, foam_vector, scalar_field, scale_values, schedule_entry, side_entries,
    vector_field,
};
use super::parts::baffle_patch;
use super::{
    ArtificialViscosity, ArtificialViscosityScale, Convection, DragTreatment, FoamCase, FoamPatch,
    PressureVelocityCoupling, RenderError, VelocityBc, WriteControl,
};
use crate::case::fluid::Preconditioner;
use crate::cfd::BoxFace;

/// Placeholder values of the `box` template for `case` (validated first).
pub fn box_values(case: &FoamCase) -> Result<BTreeMap<String, String>, RenderError> {
    case.validate()?;
    let mut v = BTreeMap::new();
    let mut set = |k: &str, s: String| {
        v.insert(k.to_string(), s);
    };
    let l = &case.layout;
    for (a, axis) in ["X", "Y", "Z"].iter().enumerate() {
        let lo = l.origin[a];
        let hi = lo + l.dims[a] as f64 * l.spacing[a];
        set(&format!("N{axis}"), l.dims[a].to_string());
        set(&format!("{axis}0"), foam_scalar(lo));
        set(&format!("{axis}1"), foam_scalar(hi));
    }
    set("DT", foam_scalar(case.dt));
    set("END_TIME", foam_scalar(case.end_time));
    let (wc, wi) = match case.write {
        WriteControl::TimeStep(n) => ("timeStep", n.to_string()),
        WriteControl::RunTime(t) => ("runTime", foam_scalar(t)),
    };
    set("WRITE_CONTROL", wc.into());
    set("WRITE_INTERVAL", wi);
    // The backend selects the FIFOs with -fifo <dir>; a stand-alone run stays file based.
    set("COUPLING_MODE", "none".into());
    set("COUPLING_INPUT", String::new());
    set("COUPLING_OUTPUT", String::new());
    set("COUPLING_LOG_INTERVAL", case.log_interval.to_string());
    set("COUPLING_SPIN_WAIT", format!("{:e}", case.spin_wait));
    set("PROCS", case.procs.to_string());
    let mut split = [1usize; 3];
    split[case.decompose_axis()] = case.procs;
    set(
        "DECOMPOSE_N",
        format!("{} {} {}", split[0], split[1], split[2]),
    );
    let num = &case.numerics;
    set(
        "DIV_SCHEME",
        match num.convection {
            Convection::Upwind => "upwind",
            Convection::Linear => "linear",
        }
        .into(),
    );
    set(
        "MOMENTUM_PREDICTOR",
        if num.momentum_predictor { "yes" } else { "no" }.into(),
    );
    set("N_CORRECTORS", num.n_correctors.to_string());
    set("NU", foam_scalar(case.viscosity / case.density));
    set(
        "DRAG_TREATMENT",
        match num.drag_treatment {
            DragTreatment::Implicit => "implicit",
            DragTreatment::Explicit => "explicit",
        }
        .into(),
    );
    set("DDT_CORR", if num.ddt_corr { "yes" } else { "no" }.into());
    set(
        "PV_COUPLING",
        match num.coupling {
            PressureVelocityCoupling::FaceFlux => "faceFlux",
            PressureVelocityCoupling::CellGradient => "cellGradient",
        }
        .into(),
    );
    let (avt, avc, avs) = match num.artificial_viscosity {
        ArtificialViscosity::None => ("none", 0.0, "constant"),
        ArtificialViscosity::ImplicitLaplacian { c, scale } => (
            "implicitLaplacian",
            c,
            match scale {
                ArtificialViscosityScale::Constant => "constant",
                ArtificialViscosityScale::AbsDivU => "absDivU",
            },
        ),
        ArtificialViscosity::Explicit { l_squared } => ("explicit", l_squared, "constant"),
    };
    set("ART_VISC_TYPE", avt.into());
    set("ART_VISC_C", foam_scalar(avc));
    set("ART_VISC_SCALE", avs.into());
    for (key, c, incomplete) in [("P", &num.solvers.p, "DIC"), ("U", &num.solvers.u, "DILU")] {
        let pre = match c.preconditioner {
            Preconditioner::Incomplete => incomplete,
            Preconditioner::Jacobi => "diagonal",
            Preconditioner::None => "none",
        };
        set(&format!("{key}_PRECONDITIONER"), pre.into());
        set(&format!("{key}_TOLERANCE"), foam_scalar(c.tolerance));
        set(&format!("{key}_REL_TOL"), foam_scalar(c.rel_tol));
        set(&format!("{key}_MAX_ITER"), c.max_iterations.to_string());
    }
    let init = &case.initial;
    set("U_INTERNAL", vector_field(&init.velocity));
    set(
        "P_INTERNAL",
        scalar_field(&scale_values(&init.pressure, 1.0 / case.density)),
    );
    set("N_INTERNAL", scalar_field(&init.porosity));
    set("NOLD_INTERNAL", scalar_field(&init.porosity_old));
    set("KSL_INTERNAL", scalar_field(&init.ksl));
    set("UP_INTERNAL", vector_field(&init.particle_velocity));
    for (side, patch) in BoxFace::ALL.iter().zip(&case.patches) {
        let s = side.name().to_uppercase();
        let (kind, u, p, n, other) = side_entries(patch, case.density);
        set(&format!("{s}_TYPE"), kind.into());
        let u = match &case.inlet_schedule {
            Some(sch) if sch.face == *side => schedule_entry(sch),
            _ => u,
        };
        set(&format!("U_{s}"), u);
        set(&format!("P_{s}"), p);
        set(&format!("N_{s}"), n.clone());
        set(&format!("NOLD_{s}"), n);
        set(&format!("KSL_{s}"), other.clone());
        set(&format!("UP_{s}"), other);
    }
    // Patches made after blockMesh: parts with faces, then both sides of each baffle.
    let mut extra: [String; 6] = Default::default();
    let mut add = |name: &str, patch: &FoamPatch| {
        let (_, u, p, n, other) = side_entries(patch, case.density);
        for (text, body) in extra.iter_mut().zip([&u, &p, &n, &n, &other, &other]) {
            let _ = write!(text, "\n    {name}\n    {{\n        {body}\n    }}");
        }
    };
    for (part, faces) in case.parts.iter().zip(case.part_faces()) {
        if faces > 0 {
            add(&part.name, &part.bc);
        }
    }
    for b in &case.baffles {
        add(&baffle_patch(&b.name, 0), &FoamPatch::WALL);
        add(&baffle_patch(&b.name, 1), &FoamPatch::WALL);
    }
    for (f, text) in ["U", "P", "N", "NOLD", "KSL", "UP"].iter().zip(extra) {
        set(&format!("{f}_EXTRA_PATCHES"), text);
    }
    // Superficial inlets (sides, then parts with faces): `name (u*);` entries.
    let mut inlets = Vec::new();
    for (side, patch) in BoxFace::ALL.iter().zip(&case.patches) {
        if let VelocityBc::SuperficialInlet(u) = patch.u {
            inlets.push(format!("{} {};", side.name(), foam_vector(&u)));
        }
    }
    for (part, faces) in case.parts.iter().zip(case.part_faces()) {
        if let (VelocityBc::SuperficialInlet(u), true) = (part.bc.u, faces > 0) {
            inlets.push(format!("{} {};", part.name, foam_vector(&u)));
        }
    }
    set("SUPERFICIAL_INLETS", inlets.join("\n    "));
    Ok(v)
}
