//! Native DEM against YADE on the same `DemSetup`, step by step (SPEC §4.1, §4.2).
//!
//! Both engines integrate the same equations with the same contact parameters (YADE's
//! stiffness comes bit-exact from the pair table; the dashpot and the lagged local
//! damping are evaluated by the worker with the native formulas), so they differ only in
//! floating-point rounding: YADE forms a = f/m + g and adds the spring and the dashpot
//! separately, the native engine forms a = (m g + f)/m with one normal force. Those
//! 1-ulp differences grow at most linearly over a bounce, so the agreement must be at
//! least 10 significant digits everywhere (positions relative to their value, velocities
//! and forces relative to their largest magnitude over the run). Every run also checks
//! that both engines see the same contacts at every step.

mod yade_common;

use std::collections::BTreeMap;

use nalgebra::Vector3;
use yade_common::*;
use yadefoam::backends::yade::{YadeDem, YadeOptions};
use yadefoam::backends::DemBackend;
use yadefoam::dem::setup::{DemSetup, FirstStepMode, LocalDampingVelocity};
use yadefoam::dem::NativeDem;

/// Required agreement [significant digits].
const MIN_DIGITS: f64 = 10.0;

#[derive(Debug, Default)]
struct Agreement {
    pos: f64,
    vel: f64,
    force: f64,
    /// Kinetic energy, relative to its largest value over the run.
    energy: f64,
    /// Worst position difference relative to the largest displacement from the start.
    disp: f64,
    steps: u64,
    contact_steps: u64,
}

fn worst(d: f64, scale: f64) -> f64 {
    if d == 0.0 {
        17.0
    } else {
        -(d / scale).log10()
    }
}

/// Run both engines `steps` steps, `per` steps per exchange, comparing every exchange.
fn compare(label: &str, opts: &YadeOptions, setup: &DemSetup, steps: u64, per: u64) -> Agreement {
    let dir = tempfile::tempdir().unwrap();
    let mut yade = YadeDem::start_with(setup, dir.path(), opts).unwrap();
    let mut native = NativeDem::new(setup.clone());
    let n = setup.particles.len();
    let zero = vec![Vector3::zeros(); n];
    let x0: Vec<_> = setup.particles.iter().map(|p| p.position).collect();
    let (mut dpos, mut dvel, mut dforce) = (0.0f64, 0.0f64, 0.0f64);
    let (mut vmax, mut fmax, mut dispmax) = (0.0f64, 0.0f64, 0.0f64);
    let mut rel_pos = 0.0f64;
    let (mut dke, mut kemax) = (0.0f64, 0.0f64);
    let mut contact_steps = 0;
    let mut done = 0;
    while done < steps {
        yade.advance(per, &zero).unwrap();
        native.advance(per, &zero).unwrap();
        done += per;
        assert_eq!(yade.steps_done(), native.steps_done());
        assert!((yade.time() - native.time()).abs() <= 1e-15 * native.time());
        for (i, start) in x0.iter().enumerate() {
            let (py, pn) = (yade.positions()[i], native.positions()[i]);
            let (vy, vn) = (yade.velocities()[i], native.velocities()[i]);
            dpos = dpos.max((py - pn).norm());
            rel_pos = rel_pos.max((py - pn).norm() / pn.norm());
            dispmax = dispmax.max((pn - start).norm());
            dvel = dvel.max((vy - vn).norm());
            vmax = vmax.max(vn.norm());
        }
        let sy = yade.stats();
        let sn = native.stats();
        assert_eq!(
            sy.contacts, sn.contacts,
            "{label}: step {done}: YADE has {} contacts, native {}",
            sy.contacts, sn.contacts
        );
        if sn.contacts > 0 {
            contact_steps += 1;
        }
        let cy: BTreeMap<_, _> = yade
            .contact_forces()
            .iter()
            .map(|c| ((c.a, c.b), c.normal_force))
            .collect();
        let cn: BTreeMap<_, _> = native
            .contact_forces()
            .iter()
            .map(|c| ((c.a, c.b), c.normal_force))
            .collect();
        assert_eq!(
            cy.keys().collect::<Vec<_>>(),
            cn.keys().collect::<Vec<_>>(),
            "{label}: step {done}: contact pairs differ"
        );
        for (k, f) in &cn {
            dforce = dforce.max((cy[k] - f).abs());
            fmax = fmax.max(f.abs());
        }
        dforce = dforce.max((sy.max_contact_force - sn.max_contact_force).abs());
        dforce = dforce.max((sy.max_unbalanced_force - sn.max_unbalanced_force).abs());
        dke = dke.max((sy.kinetic_energy - sn.kinetic_energy).abs());
        kemax = kemax.max(sn.kinetic_energy);
    }
    yade.finish().unwrap();
    let a = Agreement {
        pos: worst(rel_pos, 1.0),
        vel: worst(dvel, vmax),
        force: if fmax > 0.0 {
            worst(dforce, fmax)
        } else {
            17.0
        },
        energy: worst(dke, kemax),
        disp: worst(dpos, dispmax),
        steps,
        contact_steps,
    };
    eprintln!(
        "{label:38} digits: position {:5.2}  velocity {:5.2}  force {:5.2}  energy {:5.2}  \
         (displacement {:5.2}); {} steps, {} with contacts",
        a.pos, a.vel, a.force, a.energy, a.disp, a.steps, a.contact_steps
    );
    a
}

fn check(label: &str, a: &Agreement, min: f64) {
    assert!(a.contact_steps > 0, "{label}: no contact happened");
    for (what, d) in [
        ("position", a.pos),
        ("velocity", a.vel),
        ("force", a.force),
        ("kinetic energy", a.energy),
    ] {
        assert!(
            d >= min,
            "{label}: {what} agrees to {d:.2} digits only (need {min})"
        );
    }
}

#[test]
fn single_sphere_first_bounce_agrees() {
    let Some(opts) = yade_or_skip("single_sphere_first_bounce_agrees") else {
        return;
    };
    // Δt = 1e-3 s (SPEC §4.1): the first bounce ends at the apex near 0.88 s undamped,
    // 0.61 s viscous, 0.74 s local; 900 steps cover each (one exchange per step).
    for mode in [
        FirstStepMode::Leapfrog,
        FirstStepMode::Yade,
        FirstStepMode::Pfc,
    ] {
        for (kind, d) in [
            ("none", damping(0.0, 0.0)),
            ("viscous 0.3", damping(0.3, 0.0)),
            ("local 0.3", damping(0.0, 0.3)),
            ("local 0.3 lagged", {
                let mut d = damping(0.0, 0.3);
                d.local_velocity = LocalDampingVelocity::Lagged;
                d
            }),
            ("viscous 0.3 clamped", {
                let mut d = damping(0.3, 0.0);
                d.clamp_tension = true;
                d
            }),
        ] {
            let label = format!("sphere {mode:?} {kind}");
            let setup = single_sphere(1e-3, mode, d);
            let a = compare(&label, &opts, &setup, 900, 1);
            check(&label, &a, MIN_DIGITS);
        }
    }
}

#[test]
fn two_stacked_spheres_agree() {
    let Some(opts) = yade_or_skip("two_stacked_spheres_agree") else {
        return;
    };
    // SPEC §4.2 over 0.2 s at Δt = 1e-4 s, 10 steps per exchange; both densities orders.
    for mode in [FirstStepMode::Yade, FirstStepMode::Leapfrog] {
        for (kind, d) in [
            ("none", damping(0.0, 0.0)),
            ("viscous 0.3", damping(0.3, 0.0)),
            ("local 0.3", damping(0.0, 0.3)),
        ] {
            for swapped in [false, true] {
                let mut setup = two_spheres(1e-4, mode, d);
                if swapped {
                    setup.particles[0].material = 0;
                    setup.particles[1].material = 2;
                }
                let label = format!(
                    "two spheres {mode:?} {kind}{}",
                    if swapped { " swapped" } else { "" }
                );
                let a = compare(&label, &opts, &setup, 2000, 10);
                check(&label, &a, MIN_DIGITS);
            }
        }
    }
}

#[test]
fn frict_visco_dashpot_is_close_at_walls_and_off_by_the_overlap_ratio_between_spheres() {
    // YADE's own viscous law (YadeDashpot::FrictVisco) rescales the normal velocity by
    // (r_1 + r_2)/(r_1 + r_2 − δ); at walls r_1 = 1e8 r (`hertzian`), so the rescaling
    // is 1 + δ/(1e8 r) ≈ 1 + 3e-9 there: 7 digits are required at walls.
    let Some(opts) = yade_or_skip(
        "frict_visco_dashpot_is_close_at_walls_and_off_by_the_overlap_ratio_between_spheres",
    ) else {
        return;
    };
    let opts = YadeOptions {
        dashpot: yadefoam::backends::yade::YadeDashpot::FrictVisco,
        ..opts
    };
    // single sphere on a wall: the dashpot is off by ε ≈ δ/(1e8 r) ≤ 3e-9 relative,
    // so the bounce differs at the 1e-9..1e-8 level; 7 digits leave a margin of ~10
    // for the growth of that difference over the ~80 contact steps.
    for mode in [
        FirstStepMode::Leapfrog,
        FirstStepMode::Yade,
        FirstStepMode::Pfc,
    ] {
        let label = format!("sphere {mode:?} viscous 0.3 frict_visco");
        let a = compare(
            &label,
            &opts,
            &single_sphere(1e-3, mode, damping(0.3, 0.0)),
            900,
            1,
        );
        check(&label, &a, 7.0);
    }
    // two spheres: the 1–2 dashpot is ~11 % stronger (δ12 ≈ 0.02 m, 2r = 0.2 m); the
    // trajectories then differ at the 1e-4 level of the positions, far from 10 digits.
    let label = "two spheres Yade viscous 0.3 frict_visco";
    let a = compare(
        label,
        &opts,
        &two_spheres(1e-4, FirstStepMode::Yade, damping(0.3, 0.0)),
        2000,
        10,
    );
    assert!(
        a.pos < 8.0,
        "{label}: unexpectedly close ({:.2} digits)",
        a.pos
    );
    assert!(a.pos > 2.0, "{label}: far off ({:.2} digits)", a.pos);
}
