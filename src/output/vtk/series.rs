//! Time series of frames, one per stream (particles, fluid), each with its `.pvd`.
//!
//! In the folder `dir` given at creation, a stream named `<stage>_<kind>` (or `<kind>`
//! without a stage) writes
//!
//! ```text
//! dir/<stage>_<kind>.pvd                         the collection: every frame so far
//! dir/<stage>_<kind>/<stage>_<kind>_000000.vtp   frame 0 (.vtr for the fluid)
//! dir/<stage>_<kind>/<stage>_<kind>_000001.vtp   …
//! ```
//!
//! Each frame file is written whole (temporary file, then rename) before the `.pvd` is
//! rewritten the same way to list it, so a run interrupted at any point leaves a `.pvd`
//! that ParaView opens, with every frame completed so far; no closing call is needed.
//!
//! A run continued from a checkpoint continues its streams from the frames listed then
//! ([`StreamState`], [`ParticleSeries::resume`], [`FluidSeries::resume`]): the `.pvd` is
//! rewritten as it was and the next frame takes the next number.

use std::path::{Path, PathBuf};

use super::atomic::write_atomic;
use super::error::VtkError;
use super::fluid::{fluid_bytes, FluidFrame, FluidGrid};
use super::particles::{particles_bytes, ParticleFrame};
use super::pvd::Pvd;

/// The name of a stream: `<stage>_<kind>`, or `<kind>` without a stage. A stage name is
/// made of ASCII letters, digits, `-` and `_`.
pub fn stream_name(stage: Option<&str>, kind: &str) -> Result<String, VtkError> {
    let name = match stage {
        Some(s) => format!("{s}_{kind}"),
        None => kind.to_string(),
    };
    let why = if stage == Some("") {
        Some("the stage name is empty")
    } else if !name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        Some("only ASCII letters, digits, `-` and `_` may be used")
    } else {
        None
    };
    match why {
        Some(why) => Err(VtkError::Name { name, why }),
        None => Ok(name),
    }
}

/// What a series wrote (for the run's summary).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SeriesSummary {
    /// The `.pvd` file (absent when no frame was written).
    pub pvd: PathBuf,
    /// Frames written.
    pub frames: usize,
    /// Time of the last frame [s].
    pub last_time: Option<f64>,
}

/// The frames a stream has listed, saved with a checkpoint to continue it after a
/// restart as if it had never stopped.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct StreamState {
    /// (time [s], file relative to the `.pvd`'s folder, `/`-separated) of every frame, in
    /// the order written.
    pub frames: Vec<(f64, String)>,
}

/// The naming and `.pvd` bookkeeping shared by the streams.
#[derive(Debug)]
struct Stream {
    name: String,
    frames_dir: PathBuf,
    extension: &'static str,
    pvd: Pvd,
}

impl Stream {
    fn create(
        dir: &Path,
        stage: Option<&str>,
        kind: &str,
        extension: &'static str,
    ) -> Result<Self, VtkError> {
        let name = stream_name(stage, kind)?;
        let frames_dir = dir.join(&name);
        std::fs::create_dir_all(&frames_dir).map_err(|e| VtkError::io(&frames_dir, e))?;
        Ok(Stream {
            pvd: Pvd::new(dir.join(format!("{name}.pvd"))),
            name,
            frames_dir,
            extension,
        })
    }

    /// The file name of frame `k` (in `frames_dir`).
    fn frame_file(&self, k: usize) -> String {
        format!("{}_{k:06}.{}", self.name, self.extension)
    }

    /// List the frames of `state` (written before a checkpoint, in `dir`) and rewrite the
    /// `.pvd` as it was then. Each must be the file this stream names its frame of that
    /// number, present on disk; their times must increase.
    fn resume(&mut self, dir: &Path, state: StreamState) -> Result<(), VtkError> {
        for (k, (_, file)) in state.frames.iter().enumerate() {
            let expected = format!("{}/{}", self.name, self.frame_file(k));
            let why = if *file != expected {
                format!("frame {k} is `{file}`, this stream writes `{expected}`")
            } else if !dir.join(file).is_file() {
                format!("frame {k} (`{file}`) is missing")
            } else {
                continue;
            };
            return Err(VtkError::Resume {
                path: self.pvd.path().to_path_buf(),
                why,
            });
        }
        self.pvd.restore(state.frames)
    }

    fn state(&self) -> StreamState {
        StreamState {
            frames: self.pvd.frames().to_vec(),
        }
    }

    /// Write the next frame's file from `bytes` (made for the path it gets) and list it.
    fn write(
        &mut self,
        time: f64,
        bytes: impl FnOnce(&Path) -> Result<Vec<u8>, VtkError>,
    ) -> Result<PathBuf, VtkError> {
        self.pvd.check_time(time)?;
        let file = self.frame_file(self.pvd.len());
        let path = self.frames_dir.join(&file);
        write_atomic(&path, &bytes(&path)?)?;
        self.pvd.push(time, format!("{}/{file}", self.name))?;
        Ok(path)
    }

    fn summary(&self) -> SeriesSummary {
        SeriesSummary {
            pvd: self.pvd.path().to_path_buf(),
            frames: self.pvd.len(),
            last_time: self.pvd.last_time(),
        }
    }
}

/// The particle stream of one stage: `.vtp` frames and their `.pvd`.
#[derive(Debug)]
pub struct ParticleSeries {
    stream: Stream,
}

impl ParticleSeries {
    /// Start the stream `<stage>_particles` (or `particles`) in `dir`, creating its frame
    /// folder. Nothing else is written until the first frame.
    pub fn create(dir: &Path, stage: Option<&str>) -> Result<Self, VtkError> {
        Ok(ParticleSeries {
            stream: Stream::create(dir, stage, "particles", "vtp")?,
        })
    }

    /// Continue the stream `<stage>_particles` in `dir` after a checkpoint from the frames
    /// of `state` ([`ParticleSeries::state`] then), rewriting its `.pvd` as it was.
    pub fn resume(dir: &Path, stage: Option<&str>, state: StreamState) -> Result<Self, VtkError> {
        let mut s = ParticleSeries::create(dir, stage)?;
        s.stream.resume(dir, state)?;
        Ok(s)
    }

    /// The frames listed so far, for a checkpoint.
    pub fn state(&self) -> StreamState {
        self.stream.state()
    }

    /// Write a frame at simulated time `time` [s] (after the previous frame's) and list it
    /// in the `.pvd`; returns the frame's path.
    pub fn write(&mut self, time: f64, frame: &ParticleFrame) -> Result<PathBuf, VtkError> {
        self.stream.write(time, |p| particles_bytes(p, frame))
    }

    /// The `.pvd` file.
    pub fn pvd_path(&self) -> &Path {
        self.stream.pvd.path()
    }

    /// What was written so far.
    pub fn summary(&self) -> SeriesSummary {
        self.stream.summary()
    }

    /// End the stream. The `.pvd` is already complete after every frame; this only
    /// reports what was written.
    pub fn finish(self) -> SeriesSummary {
        self.stream.summary()
    }
}

/// The fluid stream of one stage: `.vtr` frames on one grid and their `.pvd`.
#[derive(Debug)]
pub struct FluidSeries {
    grid: FluidGrid,
    stream: Stream,
}

impl FluidSeries {
    /// Start the stream `<stage>_fluid` (or `fluid`) in `dir` on `grid`, creating its frame
    /// folder. Nothing else is written until the first frame.
    pub fn create(dir: &Path, stage: Option<&str>, grid: FluidGrid) -> Result<Self, VtkError> {
        Ok(FluidSeries {
            grid,
            stream: Stream::create(dir, stage, "fluid", "vtr")?,
        })
    }

    /// Continue the stream `<stage>_fluid` in `dir` on `grid` after a checkpoint from the
    /// frames of `state` ([`FluidSeries::state`] then), rewriting its `.pvd` as it was.
    pub fn resume(
        dir: &Path,
        stage: Option<&str>,
        grid: FluidGrid,
        state: StreamState,
    ) -> Result<Self, VtkError> {
        let mut s = FluidSeries::create(dir, stage, grid)?;
        s.stream.resume(dir, state)?;
        Ok(s)
    }

    /// The frames listed so far, for a checkpoint.
    pub fn state(&self) -> StreamState {
        self.stream.state()
    }

    /// The grid every frame is written on.
    pub fn grid(&self) -> &FluidGrid {
        &self.grid
    }

    /// Write a frame at simulated time `time` [s] (after the previous frame's) and list it
    /// in the `.pvd`; returns the frame's path.
    pub fn write(&mut self, time: f64, frame: &FluidFrame) -> Result<PathBuf, VtkError> {
        let grid = &self.grid;
        self.stream.write(time, |p| fluid_bytes(p, grid, frame))
    }

    /// The `.pvd` file.
    pub fn pvd_path(&self) -> &Path {
        self.stream.pvd.path()
    }

    /// What was written so far.
    pub fn summary(&self) -> SeriesSummary {
        self.stream.summary()
    }

    /// End the stream. The `.pvd` is already complete after every frame; this only
    /// reports what was written.
    pub fn finish(self) -> SeriesSummary {
        self.stream.summary()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame<'a>(pos: &'a [[f64; 3]], r: &'a [f64], tags: &'a [u32]) -> ParticleFrame<'a> {
        ParticleFrame {
            positions: pos,
            radii: r,
            velocities: pos,
            angular_velocities: pos,
            fluid_forces: pos,
            contact_forces: r,
            tags,
            fixed: None,
        }
    }

    #[test]
    fn stream_names() {
        assert_eq!(stream_name(None, "fluid").unwrap(), "fluid");
        assert_eq!(
            stream_name(Some("settle"), "particles").unwrap(),
            "settle_particles"
        );
        assert_eq!(
            stream_name(Some("load 2"), "fluid")
                .unwrap_err()
                .to_string(),
            "stream name `load 2_fluid`: only ASCII letters, digits, `-` and `_` may be used"
        );
        assert!(stream_name(Some(""), "fluid").is_err());
        assert!(stream_name(Some("../x"), "fluid").is_err());
    }

    /// A series dropped without `finish` (a run interrupted between frames) leaves a
    /// well-formed `.pvd` listing every frame written, each of which exists and is whole.
    #[test]
    fn an_interrupted_series_leaves_a_valid_pvd_with_every_frame() {
        let dir = tempfile::tempdir().unwrap();
        let pos = [[0.0, 0.0, 0.1], [0.0, 0.0, 0.3]];
        let times = [0.0, 2.5e-4, 5e-4, 7.5e-4];
        {
            let mut s = ParticleSeries::create(dir.path(), Some("settle")).unwrap();
            assert!(!s.pvd_path().exists(), "nothing before the first frame");
            for (k, t) in times.iter().enumerate() {
                let r = [0.05, 0.05 + k as f64 * 1e-3];
                let p = s.write(*t, &frame(&pos, &r, &[0, 1])).unwrap();
                assert_eq!(
                    p,
                    dir.path()
                        .join(format!("settle_particles/settle_particles_{k:06}.vtp"))
                );
                // After every frame the .pvd lists exactly the frames so far.
                let listed = parse_pvd(&dir.path().join("settle_particles.pvd"));
                assert_eq!(listed.len(), k + 1);
            }
            // Dropped here without finish().
        }
        let listed = parse_pvd(&dir.path().join("settle_particles.pvd"));
        let got_times: Vec<f64> = listed.iter().map(|(t, _)| *t).collect();
        assert_eq!(got_times, times);
        for (k, (_, file)) in listed.iter().enumerate() {
            assert_eq!(
                file,
                &format!("settle_particles/settle_particles_{k:06}.vtp")
            );
            let text = std::fs::read_to_string(dir.path().join(file)).unwrap();
            assert!(text.trim_end().ends_with("</VTKFile>"), "{file} is whole");
        }
        // No temporary file is left behind.
        for d in [
            dir.path().to_path_buf(),
            dir.path().join("settle_particles"),
        ] {
            for e in std::fs::read_dir(d).unwrap() {
                let name = e.unwrap().file_name().to_string_lossy().into_owned();
                assert!(!name.ends_with(".tmp"), "{name}");
            }
        }
    }

    /// A stream resumed from the frames listed at a checkpoint rewrites its `.pvd` as it
    /// was and goes on as the stream that never stopped.
    #[test]
    fn a_resumed_series_continues_the_uninterrupted_one() {
        let (whole, cut) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let pos = [[0.0, 0.0, 0.1]];
        let f = |k: usize| [0.05 + k as f64 * 1e-3];
        let mut s = ParticleSeries::create(whole.path(), Some("run")).unwrap();
        let mut c = ParticleSeries::create(cut.path(), Some("run")).unwrap();
        for k in 0..3 {
            s.write(k as f64, &frame(&pos, &f(k), &[0])).unwrap();
            c.write(k as f64, &frame(&pos, &f(k), &[0])).unwrap();
        }
        let state = c.state();
        let pvd = std::fs::read(c.pvd_path()).unwrap();
        // A frame after the checkpoint, lost with the run.
        c.write(3.0, &frame(&pos, &f(3), &[0])).unwrap();
        drop(c);
        std::fs::remove_file(cut.path().join("run_particles/run_particles_000003.vtp")).unwrap();
        let mut c = ParticleSeries::resume(cut.path(), Some("run"), state.clone()).unwrap();
        assert_eq!(std::fs::read(c.pvd_path()).unwrap(), pvd);
        for k in 3..5 {
            s.write(k as f64, &frame(&pos, &f(k), &[0])).unwrap();
            c.write(k as f64, &frame(&pos, &f(k), &[0])).unwrap();
        }
        for file in [
            "run_particles.pvd",
            "run_particles/run_particles_000003.vtp",
            "run_particles/run_particles_000004.vtp",
        ] {
            assert_eq!(
                std::fs::read(cut.path().join(file)).unwrap(),
                std::fs::read(whole.path().join(file)).unwrap(),
                "{file}"
            );
        }
        // Frames of another stream, or missing on disk: refused.
        let e = ParticleSeries::resume(cut.path(), Some("settle"), state.clone())
            .unwrap_err()
            .to_string();
        assert!(e.contains("this stream writes `settle_particles/"), "{e}");
        std::fs::remove_file(cut.path().join("run_particles/run_particles_000001.vtp")).unwrap();
        let e = ParticleSeries::resume(cut.path(), Some("run"), state)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("frame 1 (`run_particles/run_particles_000001.vtp`) is missing"),
            "{e}"
        );
    }

    #[test]
    fn a_refused_frame_changes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let pos = [[0.0; 3]];
        let mut s = ParticleSeries::create(dir.path(), None).unwrap();
        s.write(1.0, &frame(&pos, &[0.1], &[0])).unwrap();
        let before = std::fs::read_to_string(s.pvd_path()).unwrap();
        // Same time: refused before any file is written.
        assert!(s.write(1.0, &frame(&pos, &[0.1], &[0])).is_err());
        // Wrong length: refused, naming the frame file it would have been.
        let e = s
            .write(2.0, &frame(&pos, &[0.1, 0.2], &[0]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("particles/particles_000001.vtp: `radii`"), "{e}");
        assert_eq!(std::fs::read_to_string(s.pvd_path()).unwrap(), before);
        assert!(!dir.path().join("particles/particles_000001.vtp").exists());
        let summary = s.finish();
        assert_eq!(summary.frames, 1);
        assert_eq!(summary.last_time, Some(1.0));
    }

    /// (timestep, file) of every DataSet of a .pvd, checking the document's structure.
    fn parse_pvd(path: &Path) -> Vec<(f64, String)> {
        let text = std::fs::read_to_string(path).unwrap();
        let body = text
            .strip_prefix("<?xml version=\"1.0\"?>\n")
            .and_then(|t| {
                t.strip_prefix(
                    "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n",
                )
            })
            .and_then(|t| t.strip_suffix("  </Collection>\n</VTKFile>\n"))
            .unwrap_or_else(|| panic!("malformed .pvd:\n{text}"));
        body.lines()
            .map(|l| {
                let attr = |key: &str| {
                    let start = l.find(&format!("{key}=\"")).unwrap() + key.len() + 2;
                    let len = l[start..].find('"').unwrap();
                    l[start..start + len].to_string()
                };
                assert!(
                    l.trim_start().starts_with("<DataSet ") && l.ends_with("/>"),
                    "{l}"
                );
                (attr("timestep").parse().unwrap(), attr("file"))
            })
            .collect()
    }
}
