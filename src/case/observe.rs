//! `[observe.<name>]`: what a run measures and writes, one table per observer.
//!
//! A run's outputs are not chosen by the kind of case but declared here; each table names an
//! observer `kind` (default: the table's name, so `[observe.series]` is a `series`) and its
//! parameters. The observers themselves are in `crate::observe`.
//!
//! ```toml
//! [observe.series]                    # series.csv during the loading stage
//! interval = 1
//! [observe.profiles]
//! kind = "profile"
//! field = "pressure"
//! times = [0.01, 0.02]
//! [observe.quick]                     # quick-condition detection; stops the run
//! ```
//!
//! A case without any `[observe]` table gets the defaults of [`default_observers`].
//! To add an observer: a variant of [`ObserverSpec`] with its parameter struct here, its
//! validation in [`ObserverSpec::validate`], and its implementation in `crate::observe`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

pub use super::dem::particles::Axis;
use crate::error::{check, CaseError};

/// The stage of a run an observer watches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord, Hash)]
#[serde(rename_all = "snake_case")]
pub enum StageName {
    /// Settling to the hydrostatic state (coupled) or to rest (`[settle]`).
    Settle,
    /// The main stage (`[run]`): loading of a coupled case, or the whole of a DEM run.
    Run,
}

impl std::fmt::Display for StageName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            StageName::Settle => "settling",
            StageName::Run => "run",
        })
    }
}

fn d_run() -> StageName {
    StageName::Run
}
fn d_one() -> u64 {
    1
}

/// A quantity of a time-series row (`series` observer columns).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord, Hash)]
#[serde(rename_all = "snake_case")]
pub enum SeriesColumn {
    /// Time since the start of the stage [s].
    T,
    /// Excess pore pressure at the base of the particle bed, interpolated along the
    /// vertical line of the observer [Pa].
    PBottom,
    /// Height of the top particle's centre (the highest at the start of the stage) [m].
    TopZ,
    /// Rise of the top particle since the start of the stage [m].
    Displacement,
    /// Fall of the top particle since the start of the stage [m].
    Settlement,
    /// Height of the top particle's upper surface above the bed base [m].
    ColumnHeight,
    /// Largest contact force [N].
    MaxContactForce,
    /// Largest unbalanced force of a free particle [N].
    MaxUnbalancedForce,
    /// Convergence ratio R = max |F_unbal| / max |F_contact| (SPEC §3.8).
    Ratio,
    /// Translational kinetic energy of the particles [J].
    KineticEnergy,
    /// Number of contacts.
    Contacts,
    /// Continuity error of the fluid step (OpenFOAM "sum local").
    ContinuityError,
    /// Largest Courant number of the fluid step.
    MaxCourant,
}

impl SeriesColumn {
    /// The CSV header of the column.
    pub fn header(self) -> &'static str {
        match self {
            SeriesColumn::T => "t",
            SeriesColumn::PBottom => "p_bottom",
            SeriesColumn::TopZ => "top_z",
            SeriesColumn::Displacement => "displacement",
            SeriesColumn::Settlement => "settlement",
            SeriesColumn::ColumnHeight => "column_height",
            SeriesColumn::MaxContactForce => "max_contact_force",
            SeriesColumn::MaxUnbalancedForce => "max_unbalanced_force",
            SeriesColumn::Ratio => "ratio",
            SeriesColumn::KineticEnergy => "kinetic_energy",
            SeriesColumn::Contacts => "contacts",
            SeriesColumn::ContinuityError => "continuity_error",
            SeriesColumn::MaxCourant => "max_courant",
        }
    }

    /// Whether the column needs a fluid.
    pub fn needs_fluid(self) -> bool {
        matches!(
            self,
            SeriesColumn::PBottom | SeriesColumn::ContinuityError | SeriesColumn::MaxCourant
        )
    }
}

/// Where a vertical line of an observer stands: the point in the horizontal plane
/// (the two axes other than the vertical; default the centre of the mesh).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct LineSpec {
    /// Coordinates [m] of the line along the two horizontal axes, in axis order (x, y for
    /// a vertical z); default the mesh centre.
    pub at: Option<[f64; 2]>,
}

/// `kind = "series"`: one CSV row of chosen quantities every `interval` steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeriesSpec {
    #[serde(default = "d_run")]
    pub stage: StageName,
    /// Output file in the run folder (default `<name>.csv`).
    pub file: Option<String>,
    /// Steps between rows: fluid steps in a coupled run, DEM chunks of `output.interval`
    /// steps otherwise; >= 1.
    #[serde(default = "d_one")]
    pub interval: u64,
    /// The columns, in order (default: t, p_bottom, top_z, displacement,
    /// max_contact_force, ratio, continuity_error, max_courant for a coupled run; t,
    /// top_z, max_contact_force, ratio, kinetic_energy otherwise).
    pub columns: Option<Vec<SeriesColumn>>,
    /// CSV header names replacing the column names (same length as `columns`).
    pub header: Option<Vec<String>>,
    /// Results (summary.json key → column) taken from the stage's last step. Default:
    /// `bottom_excess_pressure_pa` (p_bottom), `surface_displacement_m` (displacement) and
    /// `column_height_m` (column_height), for those of the columns present.
    pub results: Option<BTreeMap<String, SeriesColumn>>,
    #[serde(flatten)]
    pub line: LineSpec,
}

/// Field sampled by a `profile` observer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProfileField {
    /// Excess pore pressure [Pa] (header `p`).
    Pressure,
    /// Cell porosity [-] (header `n`).
    Porosity,
    /// Vertical interstitial velocity [m/s] (header `u`).
    VelocityVertical,
    /// Vertical superficial velocity n·U [m/s] (header `q`).
    SuperficialVelocityVertical,
}

impl ProfileField {
    /// The CSV header of the value column.
    pub fn header(self) -> &'static str {
        match self {
            ProfileField::Pressure => "p",
            ProfileField::Porosity => "n",
            ProfileField::VelocityVertical => "u",
            ProfileField::SuperficialVelocityVertical => "q",
        }
    }
}

/// `kind = "profile"`: a fluid field along a vertical line of cells, z measured from the
/// base of the particle bed (the lowest sphere bottom of the initial scene).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileSpec {
    #[serde(default = "d_run")]
    pub stage: StageName,
    /// Output file (default `<name>.csv`).
    pub file: Option<String>,
    pub field: ProfileField,
    /// Times since the start of the stage [s] at which a profile is written (rows
    /// `t,z,value`); times after the end of the stage are not reached.
    #[serde(default)]
    pub times: Vec<f64>,
    /// Write one profile at the end of the stage instead (rows `z,value`).
    #[serde(default)]
    pub at_stage_end: bool,
    #[serde(flatten)]
    pub line: LineSpec,
}

/// Half a particle's buoyant weight: in a static bed the bottom contact carries at least
/// the weight of the particles above it (≥ 1 W′ for two layers), while the touching
/// particles of a liquid-fluidized bed keep brushing with forces ≪ W′ (the 1D column at
/// u* = 0.018 m/s: 9e-7 N = 0.1 W′ once quick), so contacts never vanish altogether.
fn d_eps() -> f64 {
    0.5
}
fn d_fraction() -> f64 {
    0.999
}
fn d_hold() -> f64 {
    1e-3
}
fn d_true() -> bool {
    true
}

/// `kind = "quick"`: the quick condition (SPEC §3.8, §4.3 (a)): contacts lost (the largest
/// contact force below `contacts_epsilon` × the mean buoyant weight of a particle), or the
/// base of the bed unloaded (the bottom excess pressure reaches `pressure_fraction` of the
/// buoyant weight of the solids per unit cross-section), held for `hold_time`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuickSpec {
    #[serde(default = "d_eps")]
    pub contacts_epsilon: f64,
    #[serde(default = "d_fraction")]
    pub pressure_fraction: f64,
    /// [s]; the impulsive start of an inlet gives a one-step pressure spike that is not a
    /// quick condition.
    #[serde(default = "d_hold")]
    pub hold_time: f64,
    /// Stop the stage once the condition holds (it has no steady state).
    #[serde(default = "d_true")]
    pub stop: bool,
    #[serde(flatten)]
    pub line: LineSpec,
}

/// `kind = "throat"`: the outcome of a granular flow through an opening (SPEC §4.6): the
/// particles that pass a throat — a disc of `radius` around `center`, normal to the
/// vertical — downwards, and whether an arch holds: no particle has passed for `hold_time`
/// and the convergence ratio R = max|F_unbal|/max|F_contact| is below `ratio_tolerance`
/// (the stage stops, `stable = true`), or every particle above the throat has passed
/// (`stable = false`, it stops too); the stage's end (`run.duration`) is the hard time
/// limit (`stable = false`, `decided_by = "time limit"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThroatSpec {
    /// A point of the throat's centre [m]; its vertical coordinate is the throat's height.
    pub center: [f64; 3],
    /// Radius of the opening [m] (a particle crossing the throat plane farther from the
    /// axis falls beside the funnel and is not counted).
    pub radius: f64,
    /// Radius around the axis [m] within which a particle above the throat is still to
    /// pass (default 2 × `radius`): the funnel's or the hopper's top, with the dumping bin
    /// if it stands over the funnel.
    pub catchment_radius: Option<f64>,
    /// [s] without a passing particle (with R below the tolerance) for an arch.
    #[serde(default = "d_throat_hold")]
    pub hold_time: f64,
    #[serde(default = "d_throat_ratio")]
    pub ratio_tolerance: f64,
    /// When given [m/s], "at rest" is judged on the particles still above the throat
    /// within the catchment (each slower than this) instead of the scene's R, which also
    /// counts the particles that already fell through and still bounce below.
    pub rest_speed: Option<f64>,
    /// End the stage once decided.
    #[serde(default = "d_true")]
    pub stop: bool,
}

fn d_throat_hold() -> f64 {
    0.05
}
fn d_throat_ratio() -> f64 {
    0.01
}

/// `kind = "trajectory"`: the vertical position of every particle every step
/// (`trajectory.csv`: `t` and `z`, or `z1`, `z2`, …), and the final and time-averaged
/// positions as results (`final_z_m`, `equilibrium_z_m`: mean over the second half).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    #[serde(default = "d_run")]
    pub stage: StageName,
    pub file: Option<String>,
}

/// One body of a contact pair: a particle index, or `"wall:<index>"`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum BodyRef {
    Particle(usize),
    Named(String),
}

/// `kind = "contact_forces"`: the normal force of chosen contacts every step (0 when the
/// bodies do not touch): rows `t` and one column per pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactForcesSpec {
    #[serde(default = "d_run")]
    pub stage: StageName,
    pub file: Option<String>,
    /// Pairs of bodies, e.g. `[[0, "wall:0"], [0, 1]]`.
    pub pairs: Vec<[BodyRef; 2]>,
    /// Column names, one per pair (default `F<a>_<b>`).
    pub names: Option<Vec<String>>,
}

/// `kind = "bounce"`: the events of a sphere bouncing on a wall below it (SPEC §4.1):
/// impact, lowest point, exit, apex, return to the start height, as results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BounceSpec {
    #[serde(default)]
    pub particle: usize,
    /// Height of the wall surface the sphere falls on [m].
    #[serde(default)]
    pub wall_height: f64,
}

/// `kind = "vtk"`: ParaView files of the stage every `interval` steps (fluid steps in a
/// coupled run, DEM chunks of `output.interval` steps otherwise), at its start and at its
/// end: `<stage>_particles.pvd`, `<stage>_fluid.pvd` (coupled runs) and `walls.vtp`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VtkSpec {
    #[serde(default = "d_run")]
    pub stage: StageName,
    /// Steps between frames, >= 1.
    #[serde(default = "d_one")]
    pub interval: u64,
    /// Write the fluid cells too (coupled runs).
    #[serde(default = "d_true")]
    pub fluid: bool,
    /// Write `walls.vtp`.
    #[serde(default = "d_true")]
    pub walls: bool,
}

/// `kind = "discharge"`: the volumetric discharge through a plane of cell faces every
/// `interval` steps (`t,discharge,superficial_velocity[,per_width]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DischargeSpec {
    #[serde(default = "d_run")]
    pub stage: StageName,
    pub file: Option<String>,
    #[serde(default = "d_one")]
    pub interval: u64,
    /// Normal of the plane; the discharge is positive along +axis.
    pub axis: Axis,
    /// Coordinate of the plane along `axis` [m], within the mesh; the nearest plane of cell
    /// faces is used (a mesh face included).
    pub at: f64,
    /// Only the faces whose centres lie in [min, max] along the two other axes [m] (the
    /// entry along `axis` is ignored); default the whole plane.
    pub min: Option<[f64; 3]>,
    pub max: Option<[f64; 3]>,
    /// Also write `per_width`: the discharge divided by the extent of the faces along this
    /// axis [m²/s] (the flow per unit width of a plane model).
    pub width_axis: Option<Axis>,
}

/// `kind = "cross_section"`: a fluid field along a line of cells parallel to `axis`
/// through the point `at` (the coordinates of the two other axes, in axis order; default
/// the mesh centre), at given times (rows `t,<axis>,value`) or at the end of the stage
/// (rows `<axis>,value`); coordinates are the cell centres [m].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossSectionSpec {
    #[serde(default = "d_run")]
    pub stage: StageName,
    pub file: Option<String>,
    pub field: ProfileField,
    pub axis: Axis,
    pub at: Option<[f64; 2]>,
    #[serde(default)]
    pub times: Vec<f64>,
    #[serde(default)]
    pub at_stage_end: bool,
}

/// `kind = "bed"`: the particle bed seen by the fluid, every `interval` steps
/// (`t,superficial_velocity,pressure_drop,bed_height,porosity,top_height`;
/// `crate::observe::bed`). Every coupled case has one (named `bed`) unless it declares an
/// observer of this kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BedSpec {
    #[serde(default = "d_run")]
    pub stage: StageName,
    pub file: Option<String>,
    #[serde(default = "d_one")]
    pub interval: u64,
}

impl Default for BedSpec {
    fn default() -> Self {
        BedSpec {
            stage: StageName::Run,
            file: None,
            interval: 1,
        }
    }
}

/// `kind = "exit_gradient"`: seepage under a structure (SPEC §4.4): at the end of every
/// level of the head schedule (`[head]`) the discharge through the `outflow` part, the
/// exit gradient of the `cell` beside the structure, the porosities and the lift of the
/// grains `beside` it; the run stage stops when those grains are lifted by more than
/// `lift` (the quick condition beside the pile). Writes `flow_vs_exit_gradient.csv` and,
/// per level k, `head_field_<k>.csv`, `head_contacts_<k>.csv`, `head_particles_<k>.csv`
/// (`crate::observe::exit_gradient`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExitGradientSpec {
    /// The curve's file (default `flow_vs_exit_gradient.csv`).
    pub file: Option<String>,
    /// A point [m] inside the exit cell: the top cell on the downstream side of the
    /// structure (cell 66 of SPEC §4.4's 12 × 6 mesh). Default: the cell behind the
    /// `outflow` part next to the nearest `cfd.baffles` plane, on any mesh.
    #[serde(default)]
    pub cell: Option<[f64; 3]>,
    /// The boundary part (`cfd.patches.<face>.parts`) the discharge leaves through.
    pub outflow: String,
    /// The particles watched for lift: those whose centre lies in this box at the start of
    /// the run stage.
    pub beside: BoxSpec,
    /// Rise [m] of any watched particle above its height at the start of the run stage that
    /// counts as lifted (quick); default one largest particle diameter.
    pub lift: Option<f64>,
    /// End the run stage when lifted (default true).
    #[serde(default = "d_true")]
    pub stop: bool,
    /// n_f/n_d of the flow net for the Darcy discharges k·h_L·n_f/n_d (SPEC §4.4 Eq. 7.1;
    /// 4/9 after the erratum).
    #[serde(default = "d_flow_net_ratio")]
    pub flow_net_ratio: f64,
}

/// An axis-aligned box `{ from = [x, y, z], to = [x, y, z] }` [m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    pub from: [f64; 3],
    pub to: [f64; 3],
}

impl BoxSpec {
    /// Whether `p` lies in the box (bounds included).
    pub fn contains(&self, p: &nalgebra::Vector3<f64>) -> bool {
        (0..3).all(|a| p[a] >= self.from[a] && p[a] <= self.to[a])
    }
}

fn d_flow_net_ratio() -> f64 {
    4.0 / 9.0
}

fn d_packing_interval() -> u64 {
    10
}
fn d_steady_fraction() -> f64 {
    0.005
}
fn d_steady_window() -> f64 {
    2.0e-3
}
fn d_packing_min_time() -> f64 {
    4.0e-3
}
fn d_shear_fraction() -> f64 {
    0.1
}

/// `kind = "packing"`: a bed packed by upward flow against a porous top frit (SPEC §4.5,
/// the chromatography column): rows `t,bottom_pressure,bed_length,bed_bottom,bed_top,
/// mean_speed,max_speed` every `interval` steps; the stage stops when the bottom pressure is steady
/// and the particles at rest; results and files of the packed bed at the end
/// (`crate::observe::packing`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PackingSpec {
    pub file: Option<String>,
    #[serde(default = "d_packing_interval")]
    pub interval: u64,
    /// Largest relative change of the bottom pressure over `steady_window` [-].
    #[serde(default = "d_steady_fraction")]
    pub steady_fraction: f64,
    #[serde(default = "d_steady_window")]
    pub steady_window: f64,
    /// Not steady before this stage time [s].
    #[serde(default = "d_packing_min_time")]
    pub min_time: f64,
    /// Mean particle speed at rest [m/s] (default steady_fraction · d_min / steady_window).
    pub rest_speed: Option<f64>,
    #[serde(default = "d_true")]
    pub stop: bool,
    /// The shear layer ends where the band bend falls below this fraction of the wall's.
    #[serde(default = "d_shear_fraction")]
    pub shear_fraction: f64,
}

impl Default for PackingSpec {
    fn default() -> Self {
        PackingSpec {
            file: None,
            interval: d_packing_interval(),
            steady_fraction: d_steady_fraction(),
            steady_window: d_steady_window(),
            min_time: d_packing_min_time(),
            rest_speed: None,
            stop: true,
            shear_fraction: d_shear_fraction(),
        }
    }
}

/// One observer of a case (`[observe.<name>]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ObserverSpec {
    Series(SeriesSpec),
    Profile(ProfileSpec),
    Quick(QuickSpec),
    Trajectory(TrajectorySpec),
    ContactForces(ContactForcesSpec),
    Bounce(BounceSpec),
    Vtk(VtkSpec),
    Discharge(DischargeSpec),
    CrossSection(CrossSectionSpec),
    Bed(BedSpec),
    ExitGradient(ExitGradientSpec),
    Throat(ThroatSpec),
    Packing(PackingSpec),
}

/// The observer kinds, for messages and for naming a table after its kind.
pub const OBSERVER_KINDS: &[&str] = &[
    "series",
    "profile",
    "quick",
    "trajectory",
    "contact_forces",
    "bounce",
    "vtk",
    "discharge",
    "cross_section",
    "bed",
    "exit_gradient",
    "throat",
    "packing",
];

impl ObserverSpec {
    /// The stage the observer watches.
    pub fn stage(&self) -> StageName {
        match self {
            ObserverSpec::Series(s) => s.stage,
            ObserverSpec::Profile(s) => s.stage,
            ObserverSpec::Trajectory(s) => s.stage,
            ObserverSpec::ContactForces(s) => s.stage,
            ObserverSpec::Vtk(s) => s.stage,
            ObserverSpec::Discharge(s) => s.stage,
            ObserverSpec::CrossSection(s) => s.stage,
            ObserverSpec::Bed(s) => s.stage,
            ObserverSpec::ExitGradient(_) | ObserverSpec::Packing(_) => StageName::Run,
            ObserverSpec::Quick(_) | ObserverSpec::Bounce(_) | ObserverSpec::Throat(_) => {
                StageName::Run
            }
        }
    }

    /// Whether the observer needs a fluid.
    pub fn needs_fluid(&self) -> bool {
        match self {
            ObserverSpec::Series(s) => s
                .columns
                .as_ref()
                .is_some_and(|c| c.iter().any(|c| c.needs_fluid())),
            ObserverSpec::Profile(_)
            | ObserverSpec::Quick(_)
            | ObserverSpec::Discharge(_)
            | ObserverSpec::CrossSection(_)
            | ObserverSpec::Bed(_)
            | ObserverSpec::ExitGradient(_)
            | ObserverSpec::Packing(_) => true,
            _ => false,
        }
    }

    /// Check the parameters; `key` is `observe.<name>`, `coupled` whether the case has a
    /// fluid, `particles` its number of particles.
    pub fn validate(&self, key: &str, coupled: bool, particles: usize) -> Result<(), CaseError> {
        if self.needs_fluid() && !coupled {
            return Err(CaseError::invalid(
                key,
                "this observer measures the fluid, and the case has no [fluid]",
            ));
        }
        let file = |f: &Option<String>| -> Result<(), CaseError> {
            if let Some(f) = f {
                let ok = !f.is_empty()
                    && !f.contains('/')
                    && !f.contains('\\')
                    && !f.starts_with('.')
                    && f.chars().all(|c| !c.is_control());
                if !ok {
                    return Err(CaseError::invalid(
                        format!("{key}.file"),
                        format!("`{f}` must be a plain file name inside the run folder (no `/`, no leading `.`)"),
                    ));
                }
            }
            Ok(())
        };
        match self {
            ObserverSpec::Series(s) => {
                file(&s.file)?;
                if s.interval == 0 {
                    return Err(CaseError::out_of_range(
                        format!("{key}.interval"),
                        0.0,
                        ">= 1",
                    ));
                }
                if let Some(c) = &s.columns {
                    if c.is_empty() {
                        return Err(CaseError::invalid(
                            format!("{key}.columns"),
                            "give at least one column",
                        ));
                    }
                    if let Some(h) = &s.header {
                        if h.len() != c.len() {
                            return Err(CaseError::invalid(
                                format!("{key}.header"),
                                format!("{} names for {} columns", h.len(), c.len()),
                            ));
                        }
                    }
                } else if s.header.is_some() {
                    return Err(CaseError::invalid(
                        format!("{key}.header"),
                        "renames `columns`: give the columns too",
                    ));
                }
                line(key, &s.line)
            }
            ObserverSpec::Profile(s) => {
                file(&s.file)?;
                for (i, t) in s.times.iter().enumerate() {
                    check::non_negative(&format!("{key}.times[{i}]"), *t)?;
                }
                if s.at_stage_end && !s.times.is_empty() {
                    return Err(CaseError::invalid(
                        format!("{key}.at_stage_end"),
                        "give either `times` or `at_stage_end = true`, not both",
                    ));
                }
                line(key, &s.line)
            }
            ObserverSpec::Quick(s) => {
                check::non_negative(&format!("{key}.contacts_epsilon"), s.contacts_epsilon)?;
                check::within(
                    &format!("{key}.pressure_fraction"),
                    s.pressure_fraction,
                    0.5,
                    1.0,
                )?;
                check::non_negative(&format!("{key}.hold_time"), s.hold_time)?;
                line(key, &s.line)
            }
            ObserverSpec::Trajectory(s) => file(&s.file),
            ObserverSpec::Throat(s) => {
                for a in 0..3 {
                    check::finite(&format!("{key}.center[{a}]"), s.center[a])?;
                }
                check::positive(&format!("{key}.radius"), s.radius)?;
                check::positive(&format!("{key}.hold_time"), s.hold_time)?;
                check::positive(&format!("{key}.ratio_tolerance"), s.ratio_tolerance)?;
                if let Some(v) = s.rest_speed {
                    check::positive(&format!("{key}.rest_speed"), v)?;
                }
                if let Some(c) = s.catchment_radius {
                    check::finite(&format!("{key}.catchment_radius"), c)?;
                    if !(c >= s.radius) {
                        return Err(CaseError::invalid(
                            format!("{key}.catchment_radius"),
                            format!(
                                "{c} m is below the throat's radius {} m: it must cover the \
                                 opening",
                                s.radius
                            ),
                        ));
                    }
                }
                Ok(())
            }
            ObserverSpec::Discharge(s) => {
                file(&s.file)?;
                if s.interval == 0 {
                    return Err(CaseError::out_of_range(
                        format!("{key}.interval"),
                        0.0,
                        ">= 1",
                    ));
                }
                check::finite(&format!("{key}.at"), s.at)?;
                if let (Some(lo), Some(hi)) = (s.min, s.max) {
                    for a in 0..3 {
                        if !(lo[a] <= hi[a]) {
                            return Err(CaseError::invalid(
                                format!("{key}.max[{a}]"),
                                format!("must be >= min[{a}] = {}", lo[a]),
                            ));
                        }
                    }
                }
                if s.width_axis == Some(s.axis) {
                    return Err(CaseError::invalid(
                        format!("{key}.width_axis"),
                        "must be one of the two axes in the plane, not its normal `axis`",
                    ));
                }
                Ok(())
            }
            ObserverSpec::CrossSection(s) => {
                file(&s.file)?;
                for (i, t) in s.times.iter().enumerate() {
                    check::non_negative(&format!("{key}.times[{i}]"), *t)?;
                }
                if s.at_stage_end != s.times.is_empty() {
                    return Err(CaseError::invalid(
                        format!("{key}.times"),
                        "give either `times` or `at_stage_end = true` (one of them)",
                    ));
                }
                Ok(())
            }
            ObserverSpec::ExitGradient(s) => {
                file(&s.file)?;
                for a in 0..3 {
                    if !(s.beside.from[a] <= s.beside.to[a]) {
                        return Err(CaseError::invalid(
                            format!("{key}.beside.to[{a}]"),
                            format!("must be >= beside.from[{a}] = {}", s.beside.from[a]),
                        ));
                    }
                }
                if let Some(l) = s.lift {
                    check::positive(&format!("{key}.lift"), l)?;
                }
                check::within(
                    &format!("{key}.flow_net_ratio"),
                    s.flow_net_ratio,
                    1e-3,
                    10.0,
                )?;
                Ok(())
            }
            ObserverSpec::Packing(s) => {
                file(&s.file)?;
                if s.interval == 0 {
                    return Err(CaseError::out_of_range(
                        format!("{key}.interval"),
                        0.0,
                        ">= 1",
                    ));
                }
                check::within(
                    &format!("{key}.steady_fraction"),
                    s.steady_fraction,
                    1e-9,
                    1.0,
                )?;
                check::positive(&format!("{key}.steady_window"), s.steady_window)?;
                check::non_negative(&format!("{key}.min_time"), s.min_time)?;
                if let Some(v) = s.rest_speed {
                    check::positive(&format!("{key}.rest_speed"), v)?;
                }
                check::within(
                    &format!("{key}.shear_fraction"),
                    s.shear_fraction,
                    1e-6,
                    1.0,
                )?;
                Ok(())
            }
            ObserverSpec::Bed(s) => {
                file(&s.file)?;
                if s.interval == 0 {
                    return Err(CaseError::out_of_range(
                        format!("{key}.interval"),
                        0.0,
                        ">= 1",
                    ));
                }
                Ok(())
            }
            ObserverSpec::Vtk(s) => {
                if s.interval == 0 {
                    return Err(CaseError::out_of_range(
                        format!("{key}.interval"),
                        0.0,
                        ">= 1",
                    ));
                }
                Ok(())
            }
            ObserverSpec::ContactForces(s) => {
                file(&s.file)?;
                if s.pairs.is_empty() {
                    return Err(CaseError::invalid(
                        format!("{key}.pairs"),
                        "give at least one pair of bodies",
                    ));
                }
                if let Some(n) = &s.names {
                    if n.len() != s.pairs.len() {
                        return Err(CaseError::invalid(
                            format!("{key}.names"),
                            format!("{} names for {} pairs", n.len(), s.pairs.len()),
                        ));
                    }
                }
                for (i, pair) in s.pairs.iter().enumerate() {
                    for (j, b) in pair.iter().enumerate() {
                        let k = format!("{key}.pairs[{i}][{j}]");
                        match b {
                            BodyRef::Particle(p) if *p >= particles => {
                                return Err(CaseError::invalid(
                                    k,
                                    format!("particle {p} does not exist (0..{particles})"),
                                ))
                            }
                            BodyRef::Named(w)
                                if w.strip_prefix("wall:")
                                    .and_then(|s| s.parse::<usize>().ok())
                                    .is_none() =>
                            {
                                return Err(CaseError::invalid(
                                    k,
                                    format!(
                                        "`{w}`: a body is a particle index or \"wall:<index>\""
                                    ),
                                ))
                            }
                            _ => {}
                        }
                    }
                }
                Ok(())
            }
            ObserverSpec::Bounce(s) => {
                check::finite(&format!("{key}.wall_height"), s.wall_height)?;
                if s.particle >= particles {
                    return Err(CaseError::invalid(
                        format!("{key}.particle"),
                        format!("particle {} does not exist (0..{particles})", s.particle),
                    ));
                }
                Ok(())
            }
        }
    }
}

fn line(key: &str, l: &LineSpec) -> Result<(), CaseError> {
    if let Some(at) = l.at {
        for (i, v) in at.iter().enumerate() {
            check::finite(&format!("{key}.at[{i}]"), *v)?;
        }
    }
    Ok(())
}

/// The observers of a case that declares none: for a coupled case `settling` (settle-stage
/// series), `porosity_profile` (at the end of settling), `series` and `top_particle`; for a
/// DEM-only case `trajectory`.
pub fn default_observers(coupled: bool) -> BTreeMap<String, ObserverSpec> {
    let mut m = BTreeMap::new();
    if coupled {
        m.insert("settling".into(), settling_series());
        m.insert(
            "porosity_profile".into(),
            ObserverSpec::Profile(ProfileSpec {
                stage: StageName::Settle,
                file: None,
                field: ProfileField::Porosity,
                times: Vec::new(),
                at_stage_end: true,
                line: LineSpec::default(),
            }),
        );
        m.insert(
            "series".into(),
            ObserverSpec::Series(SeriesSpec {
                stage: StageName::Run,
                file: None,
                interval: 1,
                columns: None,
                header: None,
                results: None,
                line: LineSpec::default(),
            }),
        );
        m.insert("top_particle".into(), top_particle_series());
    } else {
        m.insert(
            "trajectory".into(),
            ObserverSpec::Trajectory(TrajectorySpec {
                stage: StageName::Run,
                file: None,
            }),
        );
    }
    m
}

/// The settling series (`settling.csv`): t, top_z, ratio, max_contact_force,
/// max_unbalanced_force.
fn settling_series() -> ObserverSpec {
    ObserverSpec::Series(SeriesSpec {
        stage: StageName::Settle,
        file: None,
        interval: 1,
        columns: Some(vec![
            SeriesColumn::T,
            SeriesColumn::TopZ,
            SeriesColumn::Ratio,
            SeriesColumn::MaxContactForce,
            SeriesColumn::MaxUnbalancedForce,
        ]),
        header: None,
        results: Some(BTreeMap::new()),
        line: LineSpec::default(),
    })
}

/// The top-particle series (`top_particle.csv`: t, z).
fn top_particle_series() -> ObserverSpec {
    ObserverSpec::Series(SeriesSpec {
        stage: StageName::Run,
        file: None,
        interval: 1,
        columns: Some(vec![SeriesColumn::T, SeriesColumn::TopZ]),
        header: Some(vec!["t".into(), "z".into()]),
        results: Some(BTreeMap::new()),
        line: LineSpec::default(),
    })
}

/// Give every `[observe.<name>]` table without a `kind` the kind named like the table (a
/// table named after no kind must say its kind). Runs on the TOML tree before typing.
pub fn name_kinds(root: &mut toml::Value) -> Result<(), CaseError> {
    let Some(observe) = root.get_mut("observe") else {
        return Ok(());
    };
    let Some(table) = observe.as_table_mut() else {
        return Err(CaseError::invalid(
            "observe",
            "must be a table of observers: [observe.<name>]",
        ));
    };
    for (name, v) in table.iter_mut() {
        let Some(t) = v.as_table_mut() else {
            return Err(CaseError::invalid(
                format!("observe.{name}"),
                "must be a table: [observe.<name>] with its parameters",
            ));
        };
        if !t.contains_key("kind") {
            if OBSERVER_KINDS.contains(&name.as_str()) {
                t.insert("kind".into(), toml::Value::String(name.clone()));
            } else {
                return Err(CaseError::invalid(
                    format!("observe.{name}.kind"),
                    format!(
                        "missing; `{name}` is not an observer kind, so give one of: {}",
                        OBSERVER_KINDS.join(", ")
                    ),
                ));
            }
        }
    }
    Ok(())
}
