//! The fluid engine of each stage: a fresh fluid at rest per stage, with the stage's
//! boundary conditions (the inlet closed while settling, open in the run stage).

use std::time::Duration;

use super::error::RunError;
use crate::backends::placement::Plan;
use crate::backends::{BackendError, CfdBackend};
use crate::case::head::HeadLevel;
use crate::case::observe::StageName;
use crate::case::CoupledCase;

/// Builds the fluid engine of a stage.
pub trait CfdFactory {
    /// The engine for `stage` (at `level` of the head schedule, if the case has one),
    /// which lasts at most `end` [s] of simulated time.
    fn start(
        &mut self,
        stage: StageName,
        level: Option<HeadLevel>,
        end: f64,
    ) -> Result<Box<dyn CfdBackend>, BackendError>;
    /// The engine's name for reports ("native", "openfoam").
    fn name(&self) -> &'static str;
}

/// Fluid engines of the native solver, one fresh instance per stage.
pub struct NativeCfdFactory<'a> {
    pub case: &'a CoupledCase,
}

impl CfdFactory for NativeCfdFactory<'_> {
    fn start(
        &mut self,
        stage: StageName,
        level: Option<HeadLevel>,
        _end: f64,
    ) -> Result<Box<dyn CfdBackend>, BackendError> {
        let cfd = self.case.cfd_for(stage, level);
        let engine =
            crate::backends::native_cfd::NativeCfd::new(&self.case.fluid, &self.case.mesh, &cfd)
                .map_err(|e| BackendError::Other(format!("native fluid solver: {e}")))?;
        Ok(Box::new(engine))
    }
    fn name(&self) -> &'static str {
        "native"
    }
}

/// Fluid engines of the project's porousIcoFoam (OpenFOAM v1912), one solver process per
/// stage, each in its own case folder under the run folder (`openfoam-settle/`,
/// `openfoam-load/`, or `openfoam-load-<k>/` per level k of a head schedule), so every
/// stage can be opened in ParaView.
pub struct OpenFoamCfdFactory<'a> {
    pub case: &'a CoupledCase,
    pub dt_fluid: f64,
    pub run_dir: std::path::PathBuf,
    pub programs: crate::backends::openfoam::OpenFoamPrograms,
    /// Who polls (`backends::placement::Plan`): `cfd` for the solvers, `driver` for the
    /// orchestrator's reads of their frames. Made before anything is placed.
    pub plan: Plan,
    /// Floor of the deadlines of the solvers' frames (`run.stall_timeout`).
    pub stall_timeout: Duration,
    /// MPI ranks of each solver (1: serial; `FoamCase::procs`).
    pub procs: usize,
}

impl<'a> OpenFoamCfdFactory<'a> {
    /// Locate the OpenFOAM programs (error with an install hint when missing).
    pub fn new(
        case: &'a CoupledCase,
        dem_dt: f64,
        run_dir: &std::path::Path,
        plan: Plan,
        stall_timeout: Duration,
    ) -> Result<Self, BackendError> {
        Ok(OpenFoamCfdFactory {
            case,
            dt_fluid: case.coupling.ndf as f64 * dem_dt,
            run_dir: run_dir.to_path_buf(),
            programs: crate::backends::openfoam::OpenFoamPrograms::locate()?,
            plan,
            stall_timeout,
            procs: 1,
        })
    }
}

impl CfdFactory for OpenFoamCfdFactory<'_> {
    fn start(
        &mut self,
        stage: StageName,
        level: Option<HeadLevel>,
        end: f64,
    ) -> Result<Box<dyn CfdBackend>, BackendError> {
        use crate::backends::openfoam::render::{FoamCase, FoamInitial, WriteControl};
        let cfd = self.case.cfd_for(stage, level);
        // Time folders at the profile cadence (at most ~20 per stage).
        let every = ((end / self.dt_fluid) / 20.0).ceil().max(1.0) as u64;
        let foam = FoamCase::from_sections(
            &self.case.fluid,
            &self.case.mesh,
            &cfd,
            self.dt_fluid,
            end + 10.0 * self.dt_fluid,
            WriteControl::TimeStep(every),
            FoamInitial::default(),
        )
        .map_err(|e| BackendError::Other(format!("OpenFOAM case: {e}")))?;
        let foam = FoamCase {
            spin_wait: self.plan.cfd.as_secs_f64(),
            procs: self.procs,
            ..foam
        };
        foam.validate()
            .map_err(|e| BackendError::Other(format!("OpenFOAM case: {e}")))?;
        let dir = self.run_dir.join(match (stage, level) {
            (StageName::Settle, _) => "openfoam-settle".to_string(),
            (StageName::Run, None) => "openfoam-load".to_string(),
            (StageName::Run, Some(l)) => format!("openfoam-load-{}", l.index),
        });
        // The folder of a stage continued after a resume: the first part stays beside the
        // new one, so that ParaView still finds every time folder written.
        if std::fs::read_dir(&dir).is_ok_and(|mut d| d.next().is_some()) {
            let name = dir
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
            let mut k = 1;
            let mut part = dir.with_file_name(format!("{name}.part-{k}"));
            while part.exists() {
                k += 1;
                part = dir.with_file_name(format!("{name}.part-{k}"));
            }
            std::fs::rename(&dir, &part)?;
        }
        let opts = crate::backends::openfoam::OpenFoamOptions {
            stall_timeout: self.stall_timeout,
        };
        let mut engine = crate::backends::openfoam::OpenFoamBackend::start_with(
            &self.programs,
            &foam,
            &dir,
            &opts,
        )?;
        engine.set_driver_spin(self.plan.driver);
        Ok(Box::new(engine))
    }
    fn name(&self) -> &'static str {
        "openfoam"
    }
}

/// The fluid-engine factory of a coupled case by engine name; its OpenFOAM solvers'
/// frames are awaited at least `stall_timeout` (the case's `run.stall_timeout`) and they
/// run on `procs` MPI ranks (the native solver takes its threads from the rayon pool).
pub fn cfd_factory<'a>(
    kind: crate::backends::CfdKind,
    cc: &'a CoupledCase,
    dem_dt: f64,
    run_dir: &std::path::Path,
    plan: &Plan,
    stall_timeout: Duration,
    procs: usize,
) -> Result<Box<dyn CfdFactory + 'a>, RunError> {
    Ok(match kind {
        crate::backends::CfdKind::Native => Box::new(NativeCfdFactory { case: cc }),
        crate::backends::CfdKind::Openfoam => {
            let mut f = OpenFoamCfdFactory::new(cc, dem_dt, run_dir, *plan, stall_timeout)?;
            f.procs = procs;
            Box::new(f)
        }
    })
}
