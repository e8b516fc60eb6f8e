//! Checkpoints of a run and what `yadefoam resume` reads back.
//!
//! A checkpoint is taken between two steps of a stage (at the top of the run loop, every
//! step's rows written and every observer's verdict acted on): the engines' evolving state
//! (native DEM: particles, contacts with their tangential history, time and steps; native
//! fluid: U, p, φ, the fluid time and step, the coupling face pressure), the coupled
//! step's exchange fields (nᵒ, U, p, ∇p of the last step, the particle forces), the run
//! loop's position (stage, steps done, the stage's start values, the head schedule's level
//! and discharge history, the levels ended so far), the results so far, each observer's
//! own state ([`crate::observe::Observer::save`]), and the length and CRC-32 of every file
//! of the run folder. The generators draw their particles once, from the case's seed,
//! before the first step; nothing draws random numbers while a run steps, so there is no
//! random-number state to keep.
//!
//! The file `RUN_DIR/checkpoint.bin` is [`MAGIC`], the format number, the CRC-32 and length
//! of the payload (little-endian u32, u32, u64), then the payload: the [`Checkpoint`] as
//! MessagePack, which keeps every f64 bit for bit (NaN and infinities included). It is
//! written to `checkpoint.bin.tmp`, synced, renamed over the old one and the folder
//! synced, so a crash at any moment leaves the previous checkpoint or the new one, whole.
//!
//! On resume the checkpoint is refused, never used, when its magic, format, program
//! version, CRC or length is wrong, or when the case (reloaded from the same file with the
//! same `--set`s) no longer resolves to the same parameters. The run folder's files are
//! truncated to their checkpointed lengths, the files written after the checkpoint
//! removed, and once the observers have restored their state every file's CRC must match
//! the checkpoint's ([`verify_files`]).

use std::fs::File;
use std::io::{Read, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

pub use super::head::SchedulePosition;
use super::step::CoupledStepState;
use crate::backends::{CfdKind, DemKind};
use crate::case::observe::StageName;
use crate::output::run_dir::{create_file, LOCK_FILE};

/// The checkpoint file of a run folder.
pub const FILE: &str = "checkpoint.bin";
/// Where a checkpoint is written before it replaces [`FILE`].
pub const TMP_FILE: &str = "checkpoint.bin.tmp";
/// The first bytes of a checkpoint file.
pub const MAGIC: &[u8; 20] = b"yadefoam checkpoint\n";
/// The layout of [`Checkpoint`]; a checkpoint of another format is refused.
pub const FORMAT: u32 = 1;

/// Why a checkpoint cannot be written or used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "{path} does not exist: this run has no checkpoint (runs on the native engines write \
         one on SIGINT/SIGTERM and every --checkpoint-every)"
    )]
    Missing { path: String },
    #[error("{path} is not a yadefoam checkpoint ({why})")]
    NotACheckpoint { path: String, why: String },
    #[error("{path} is corrupt ({why}); it is not used")]
    Corrupt { path: String, why: String },
    #[error(
        "{path} was written by {what}; this is yadefoam {ours} (checkpoint format {FORMAT}): \
         resume it with the version that wrote it"
    )]
    Version {
        path: String,
        what: String,
        ours: String,
    },
    #[error(
        "{path} belongs to another case: {why}. The case file or its --set values changed \
         since the checkpoint; resume needs the case as it was"
    )]
    OtherCase { path: String, why: String },
    #[error("run folder file {path} {why}; the run cannot be resumed from its checkpoint")]
    FileChanged { path: String, why: String },
    #[error("the checkpoint cannot be written: {0}")]
    Encode(String),
}

/// When checkpoints are written (besides the last one on SIGINT/SIGTERM).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Cadence {
    /// Every this many seconds of wall-clock time (`--checkpoint-every 30s`).
    pub wall_s: Option<f64>,
    /// Every this many seconds of simulated time (`--checkpoint-every 0.05s-sim`).
    pub sim_s: Option<f64>,
}

impl Cadence {
    /// Parse `--checkpoint-every`: `30s`, `10m`, `2h` (wall clock) or `0.05s-sim`
    /// (simulated time); positive and finite.
    pub fn parse(text: &str) -> Result<Cadence, String> {
        let t = text.trim();
        let (number, unit, sim) = if let Some(n) = t.strip_suffix("s-sim") {
            (n, 1.0, true)
        } else if let Some(n) = t.strip_suffix('s') {
            (n, 1.0, false)
        } else if let Some(n) = t.strip_suffix('m') {
            (n, 60.0, false)
        } else if let Some(n) = t.strip_suffix('h') {
            (n, 3600.0, false)
        } else {
            return Err(format!(
                "--checkpoint-every `{text}`: give a duration with its unit: `30s`, `10m`, \
                 `2h` (wall clock) or `0.05s-sim` (simulated seconds)"
            ));
        };
        let v: f64 = number
            .trim()
            .parse()
            .map_err(|_| format!("--checkpoint-every `{text}`: `{number}` is not a number"))?;
        if !(v.is_finite() && v > 0.0) {
            return Err(format!(
                "--checkpoint-every `{text}`: the duration must be positive and finite"
            ));
        }
        Ok(if sim {
            Cadence {
                wall_s: None,
                sim_s: Some(v),
            }
        } else {
            Cadence {
                wall_s: Some(v * unit),
                sim_s: None,
            }
        })
    }

    /// Both cadences of `texts` (each `--checkpoint-every` given).
    pub fn parse_all(texts: &[String]) -> Result<Cadence, String> {
        let mut c = Cadence::default();
        for t in texts {
            let one = Cadence::parse(t)?;
            c.wall_s = one.wall_s.or(c.wall_s);
            c.sim_s = one.sim_s.or(c.sim_s);
        }
        Ok(c)
    }
}

/// How the run was started: what `yadefoam resume` needs to start it again.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Invocation {
    /// The case file (absolute).
    pub case_path: PathBuf,
    /// The `--set` overrides, in order.
    pub sets: Vec<String>,
    pub dem: DemKind,
    pub cfd: CfdKind,
    pub cadence: Cadence,
    /// MPI ranks of each porousIcoFoam (`--cfd-procs`; a resume takes the same unless told
    /// otherwise). 1 in checkpoints written before the option existed.
    #[serde(default = "one_rank")]
    pub cfd_procs: usize,
}

fn one_rank() -> usize {
    1
}

/// The run loop's position inside a stage.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StagePosition {
    pub stage: StageName,
    /// Steps done in the stage.
    pub n: u64,
    /// DEM steps done in a DEM-only stage.
    pub dem_steps_done: u64,
    /// The stage's start values (`observe::StageInfo`).
    pub top_particle: usize,
    pub top_z0: f64,
    pub t0: f64,
    pub step_dt: f64,
    pub level_t0: f64,
    /// The levels of the head schedule ended so far (`results.head_schedule`).
    pub levels: Vec<Value>,
    /// The head schedule's position.
    pub schedule: Option<SchedulePosition>,
    /// The fluid engine's state (a coupled stage).
    pub cfd: Option<Vec<u8>>,
    /// Each observer of the stage by name, with its state.
    pub observers: Vec<(String, Vec<u8>)>,
}

/// A file of the run folder as it was at the checkpoint.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileRecord {
    /// Relative to the run folder, `/`-separated.
    pub path: String,
    pub len: u64,
    pub crc32: u32,
}

/// Everything a run needs to go on from a step.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    /// `yadefoam <version>` that wrote it.
    pub program: String,
    /// The resolved case parameters (`summary.json` `parameters`), as JSON text.
    pub parameters: String,
    pub invocation: Invocation,
    /// Wall-clock time of the run before this checkpoint [s].
    pub wall_time_s: f64,
    /// DEM time at the checkpoint [s].
    pub dem_time_s: f64,
    /// Results so far (`summary.json` `results`).
    pub results: Map<String, Value>,
    /// Fluid steps done so far in the run.
    pub fluid_steps: u64,
    /// Where the run loop was.
    pub position: StagePosition,
    /// The DEM engine's state.
    pub dem: Vec<u8>,
    /// The coupled step's state (a coupled run, once its first fluid stage started).
    pub step: Option<CoupledStepState>,
    /// The run folder's files.
    pub files: Vec<FileRecord>,
}

/// This program, as recorded in checkpoints.
pub fn program() -> String {
    format!("yadefoam {}", env!("CARGO_PKG_VERSION"))
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> CheckpointError + '_ {
    move |source| CheckpointError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Write `cp` into the run folder `dir` atomically (temporary file, fsync, rename, fsync
/// of the folder).
pub fn write(dir: &Path, cp: &Checkpoint) -> Result<(), CheckpointError> {
    let payload =
        rmp_serde::to_vec_named(cp).map_err(|e| CheckpointError::Encode(e.to_string()))?;
    let mut bytes = Vec::with_capacity(payload.len() + 40);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&FORMAT.to_le_bytes());
    bytes.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&payload);
    let tmp = dir.join(TMP_FILE);
    let path = dir.join(FILE);
    let mut f = create_file(&tmp).map_err(io_err(&tmp))?;
    f.write_all(&bytes).map_err(io_err(&tmp))?;
    f.sync_all().map_err(io_err(&tmp))?;
    drop(f);
    std::fs::rename(&tmp, &path).map_err(io_err(&path))?;
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(io_err(dir))?;
    Ok(())
}

/// Read the checkpoint of the run folder `dir`, refusing a damaged one or one of another
/// format or program version.
pub fn read(dir: &Path) -> Result<Checkpoint, CheckpointError> {
    let path = dir.join(FILE);
    let shown = path.display().to_string();
    let mut bytes = Vec::new();
    match File::open(&path) {
        Ok(mut f) => f.read_to_end(&mut bytes).map_err(io_err(&path))?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(CheckpointError::Missing { path: shown })
        }
        Err(e) => return Err(io_err(&path)(e)),
    };
    let head = MAGIC.len() + 16;
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(CheckpointError::NotACheckpoint {
            path: shown,
            why: "its first bytes are not the checkpoint magic".into(),
        });
    }
    if bytes.len() < head {
        return Err(CheckpointError::Corrupt {
            path: shown,
            why: format!("{} bytes, shorter than its header", bytes.len()),
        });
    }
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
    let format = word(MAGIC.len());
    if format != FORMAT {
        return Err(CheckpointError::Version {
            path: shown,
            what: format!("checkpoint format {format}"),
            ours: env!("CARGO_PKG_VERSION").into(),
        });
    }
    let crc = word(MAGIC.len() + 4);
    let len = u64::from_le_bytes(bytes[MAGIC.len() + 8..head].try_into().expect("8 bytes"));
    let payload = &bytes[head..];
    if payload.len() as u64 != len {
        return Err(CheckpointError::Corrupt {
            path: shown,
            why: format!(
                "its payload has {} bytes, its header says {len}",
                payload.len()
            ),
        });
    }
    if crc32fast::hash(payload) != crc {
        return Err(CheckpointError::Corrupt {
            path: shown,
            why: "the CRC-32 of its payload does not match".into(),
        });
    }
    let cp: Checkpoint = rmp_serde::from_slice(payload).map_err(|e| CheckpointError::Corrupt {
        path: shown.clone(),
        why: format!("its payload cannot be decoded: {e}"),
    })?;
    if cp.program != program() {
        return Err(CheckpointError::Version {
            path: shown,
            what: cp.program,
            ours: env!("CARGO_PKG_VERSION").into(),
        });
    }
    Ok(cp)
}

/// The first key at which two parameter trees differ (`a.b.c: x vs y`), for
/// [`CheckpointError::OtherCase`].
pub fn first_difference(was: &Value, now: &Value, at: &str) -> Option<String> {
    match (was, now) {
        (Value::Object(a), Value::Object(b)) => {
            let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| {
                let key = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                match (a.get(k), b.get(k)) {
                    (Some(x), Some(y)) => first_difference(x, y, &key),
                    (x, y) => Some(format!(
                        "`{key}` was {} and is now {}",
                        x.map_or("absent".into(), |v| v.to_string()),
                        y.map_or("absent".into(), |v| v.to_string())
                    )),
                }
            })
        }
        (a, b) if a == b => None,
        (a, b) => Some(format!(
            "`{}` was {a} and is now {b}",
            if at.is_empty() { "parameters" } else { at }
        )),
    }
}

/// Files of the run folder a checkpoint covers: every regular file but the lock, the
/// summary, the checkpoint itself and the fluid solver's case folders (symlinks are not
/// followed and not covered).
fn covered(dir: &Path) -> std::io::Result<Vec<(String, PathBuf)>> {
    fn walk(root: &Path, rel: &str, out: &mut Vec<(String, PathBuf)>) -> std::io::Result<()> {
        let here = if rel.is_empty() {
            root.to_path_buf()
        } else {
            root.join(rel)
        };
        let mut entries: Vec<_> = std::fs::read_dir(&here)?.filter_map(Result::ok).collect();
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            let name = e.file_name().to_string_lossy().into_owned();
            let r = if rel.is_empty() {
                name.clone()
            } else {
                format!("{rel}/{name}")
            };
            let t = e.file_type()?;
            // The fluid solver's own case folders (time folders, logs) are its working
            // files: a resumed stage continues in a fresh one (`orchestrator::engines`).
            if t.is_dir() && rel.is_empty() && name.starts_with("openfoam-") {
                continue;
            }
            if t.is_dir() {
                walk(root, &r, out)?;
            } else if t.is_file()
                && !(rel.is_empty()
                    && [LOCK_FILE, "summary.json", FILE, TMP_FILE].contains(&&*name))
            {
                out.push((r, e.path()));
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, "", &mut out)?;
    Ok(out)
}

/// CRC-32 of the first `len` bytes of `path`.
fn crc_of(path: &Path, len: u64) -> std::io::Result<u32> {
    let mut f = File::open(path)?.take(len);
    let mut h = crc32fast::Hasher::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let k = f.read(&mut buf)?;
        if k == 0 {
            break;
        }
        h.update(&buf[..k]);
    }
    Ok(h.finalize())
}

/// The run folder's files now (their lengths and CRCs), for a checkpoint.
pub fn record_files(dir: &Path) -> Result<Vec<FileRecord>, CheckpointError> {
    let files = covered(dir).map_err(io_err(dir))?;
    files
        .into_iter()
        .map(|(rel, p)| {
            let len = std::fs::symlink_metadata(&p).map_err(io_err(&p))?.len();
            Ok(FileRecord {
                crc32: crc_of(&p, len).map_err(io_err(&p))?,
                path: rel,
                len,
            })
        })
        .collect()
}

/// Put the run folder back as it was at the checkpoint: each recorded file truncated to
/// its length (an error if it is missing or shorter), every other covered file removed.
pub fn rewind_files(dir: &Path, files: &[FileRecord]) -> Result<(), CheckpointError> {
    let now = covered(dir).map_err(io_err(dir))?;
    for (rel, p) in &now {
        if !files.iter().any(|f| &f.path == rel) {
            std::fs::remove_file(p).map_err(io_err(p))?;
        }
    }
    for f in files {
        let p = dir.join(&f.path);
        let changed = |why: String| CheckpointError::FileChanged {
            path: p.display().to_string(),
            why,
        };
        let meta = std::fs::symlink_metadata(&p).map_err(|e| changed(format!("is gone ({e})")))?;
        if !meta.is_file() {
            return Err(changed("is no longer a regular file".into()));
        }
        if meta.len() < f.len {
            return Err(changed(format!(
                "has {} bytes, fewer than the {} it had at the checkpoint",
                meta.len(),
                f.len
            )));
        }
        if meta.len() > f.len {
            let file = std::fs::OpenOptions::new()
                .write(true)
                .custom_flags(nix::libc::O_NOFOLLOW)
                .open(&p)
                .map_err(io_err(&p))?;
            file.set_len(f.len).map_err(io_err(&p))?;
            file.sync_all().map_err(io_err(&p))?;
        }
    }
    Ok(())
}

/// Every recorded file holds what it held at the checkpoint (after the observers
/// restored the files they rewrite whole).
pub fn verify_files(dir: &Path, files: &[FileRecord]) -> Result<(), CheckpointError> {
    for f in files {
        let p = dir.join(&f.path);
        let changed = |why: String| CheckpointError::FileChanged {
            path: p.display().to_string(),
            why,
        };
        let len = std::fs::symlink_metadata(&p)
            .map_err(|e| changed(format!("is gone ({e})")))?
            .len();
        if len != f.len || crc_of(&p, len).map_err(io_err(&p))? != f.crc32 {
            return Err(changed(
                "no longer holds what it held at the checkpoint (its length or CRC-32 differ)"
                    .into(),
            ));
        }
    }
    Ok(())
}

/// When the next checkpoint is due.
#[derive(Debug)]
pub struct Clock {
    cadence: Cadence,
    last_wall: Instant,
    last_sim: f64,
}

impl Clock {
    /// Counting from now and from simulated time `sim` [s].
    pub fn new(cadence: Cadence, sim: f64) -> Self {
        Clock {
            cadence,
            last_wall: Instant::now(),
            last_sim: sim,
        }
    }

    /// Whether a checkpoint is due at simulated time `sim` [s].
    pub fn due(&self, sim: f64) -> bool {
        self.cadence
            .wall_s
            .is_some_and(|w| self.last_wall.elapsed() >= Duration::from_secs_f64(w))
            || self
                .cadence
                .sim_s
                .is_some_and(|s| sim - self.last_sim >= s * (1.0 - 1e-9))
    }

    /// A checkpoint was written at simulated time `sim`.
    pub fn written(&mut self, sim: f64) {
        self.last_wall = Instant::now();
        self.last_sim = sim;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cadences_parse_with_their_units() {
        assert_eq!(Cadence::parse("30s").unwrap().wall_s, Some(30.0));
        assert_eq!(Cadence::parse("10m").unwrap().wall_s, Some(600.0));
        assert_eq!(Cadence::parse("2h").unwrap().wall_s, Some(7200.0));
        assert_eq!(Cadence::parse("0.05s-sim").unwrap().sim_s, Some(0.05));
        for bad in ["30", "-1s", "0s", "nans", "infm", "1 d", "s-sim"] {
            assert!(Cadence::parse(bad).is_err(), "{bad} accepted");
        }
    }

    #[test]
    fn first_difference_names_the_key() {
        let a = serde_json::json!({"dem": {"dt": 1e-5, "seed": 1}, "name": "x"});
        let b = serde_json::json!({"dem": {"dt": 2e-5, "seed": 1}, "name": "x"});
        let d = first_difference(&a, &b, "").unwrap();
        assert!(d.contains("`dem.dt`"), "{d}");
        assert_eq!(first_difference(&a, &a, ""), None);
    }
}
