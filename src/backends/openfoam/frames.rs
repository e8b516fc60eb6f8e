//! Binary frames exchanged with `porousIcoFoam` through its two FIFOs, one of each per fluid
//! step. The layout is documented in `openfoam_solver/porousIcoFoam/FRAMES.md`: little-endian
//! `u32` magic, `u64` counters, `f64` arrays in cell order (index = i + nx·(j + ny·k)), vectors
//! interleaved x y z.
//!
//! This module owns the encoding only (both directions, so that tests can play the solver);
//! [`super::OpenFoamBackend`] owns the pipes and the process. Arrays are moved with one
//! `read_exact`/`write_all` each and reinterpreted in place ([`bytemuck`]), which is exact
//! because frames and host are both little-endian. To add a field, append it in the solver
//! (coupledLoop.H), in FRAMES.md and here, in the same order.

use std::io::{self, Read, Write};

use nalgebra::Vector3;
use thiserror::Error;

#[cfg(target_endian = "big")]
compile_error!("OpenFOAM frames are little-endian and are copied without conversion");

/// "MESH": solver → driver, once.
pub const MAGIC_MESH: u32 = 0x4853_454D;
/// "IPUT": driver → solver, once per step.
pub const MAGIC_INPUT: u32 = 0x5455_5049;
/// "OUTP": solver → driver, once per step.
pub const MAGIC_OUTPUT: u32 = 0x5054_554F;
/// "END!": driver → solver, last.
pub const MAGIC_END: u32 = 0x2144_4E45;
/// "SAVE": driver → solver, between two steps: asks for a SNAP frame.
pub const MAGIC_SAVE: u32 = 0x4556_4153;
/// "SNAP": solver → driver, the reply to SAVE.
pub const MAGIC_SNAP: u32 = 0x5041_4E53;
/// "LOAD": driver → solver, before the first INPUT of a resumed run: a SNAP payload.
pub const MAGIC_LOAD: u32 = 0x4441_4F4C;
/// Most patches a SNAP frame may announce for a field.
pub const MAX_PATCHES: u64 = 1 << 16;

/// Upper bound on the cell count accepted from a frame header, so that a corrupt header cannot
/// trigger a huge allocation (2²⁸ cells ≈ 15 GB of MESH frame).
pub const MAX_CELLS: u64 = 1 << 28;

/// A malformed or interrupted frame.
#[derive(Debug, Error)]
pub enum FrameError {
    #[error("I/O error while reading {what}: {source}")]
    Io {
        what: &'static str,
        #[source]
        source: io::Error,
    },
    #[error("pipe closed while reading {what}")]
    Closed { what: &'static str },
    #[error("bad frame magic 0x{found:08X} (expected {expected})")]
    BadMagic { expected: &'static str, found: u32 },
    #[error("frame for {found} cells, expected {expected}")]
    CellCount { expected: u64, found: u64 },
    #[error("implausible cell count {0} in a frame header")]
    TooManyCells(u64),
}

/// Geometry of the fluid mesh, as sent once by the solver.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFrame {
    /// Cell centres [m].
    pub centres: Vec<Vector3<f64>>,
    /// Cell volumes [m³].
    pub volumes: Vec<f64>,
}

/// One step's input to the solver (borrowed from the caller's arrays).
#[derive(Debug, Clone, Copy)]
pub struct InputFrame<'a> {
    pub step: u64,
    /// Time at the end of the step [s].
    pub time: f64,
    /// Step length [s].
    pub dt: f64,
    /// Porosity at the end of the step [-].
    pub n: &'a [f64],
    /// Porosity at the start of the step [-].
    pub n_old: &'a [f64],
    /// β/ρ_f [1/s].
    pub ksl: &'a [f64],
    /// Cell mean particle velocity [m/s].
    pub up: &'a [Vector3<f64>],
}

/// An owned INPUT frame, as decoded on the solver side (tests).
#[derive(Debug, Clone, PartialEq)]
pub struct OwnedInputFrame {
    pub step: u64,
    pub time: f64,
    pub dt: f64,
    pub n: Vec<f64>,
    pub n_old: Vec<f64>,
    pub ksl: Vec<f64>,
    pub up: Vec<Vector3<f64>>,
}

/// What the driver sends next.
#[derive(Debug, Clone, PartialEq)]
pub enum DriverFrame {
    Input(OwnedInputFrame),
    End,
}

/// One step's result from the solver, in the solver's kinematic units.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OutputFrame {
    pub step: u64,
    /// Time at the end of the step [s].
    pub time: f64,
    /// Interstitial velocity [m/s].
    pub velocity: Vec<Vector3<f64>>,
    /// Kinematic excess pressure p/ρ_f [m²/s²].
    pub pressure: Vec<f64>,
    /// Cell-centred grad(p/ρ_f) [m/s²].
    pub pressure_gradient: Vec<Vector3<f64>>,
    /// Continuity error of the step ("sum local").
    pub continuity_error: f64,
    /// Largest interstitial Courant number of the step.
    pub max_courant: f64,
}

/// A field of a SNAP or LOAD frame: its internal values and each patch's, every component
/// (3 per vector) as f64 in OpenFOAM's order.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FieldValues {
    pub internal: Vec<f64>,
    pub patches: Vec<Vec<f64>>,
}

/// The solver's state between two steps (SNAP; sent back in LOAD on resume): what a step
/// leaves for the next (FRAMES.md).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Snapshot {
    /// The solver's time index (its time folders' cadence counts it).
    pub time_index: u64,
    /// Its time [s].
    pub time: f64,
    /// Interstitial velocity U [m/s] (3 components per value).
    pub u: FieldValues,
    /// Kinematic excess pressure p/ρ_f [m²/s²].
    pub p: FieldValues,
    /// Superficial face flux φ [m³/s] (internal faces, then patches).
    pub phi: FieldValues,
    /// A parallel solver's flux on the faces between its ranks, as each rank holds it
    /// (ranks in order; no patches): what a run resumed on the same decomposition needs
    /// to continue with the same bits. Empty from a serial solver (and in checkpoints
    /// written before it existed).
    #[serde(default)]
    pub phi_processor: FieldValues,
}

fn read_field<R: Read>(r: &mut R, components: usize, max: u64) -> Result<FieldValues, FrameError> {
    let count = |r: &mut R, what: &'static str| -> Result<usize, FrameError> {
        let n = read_u64(r, what)?;
        if n > max {
            return Err(FrameError::TooManyCells(n));
        }
        Ok(n as usize)
    };
    let n = count(r, "SNAP field count")?;
    let internal = read_f64s(r, components * n, "SNAP field")?;
    let np = read_u64(r, "SNAP patch count")?;
    if np > MAX_PATCHES {
        return Err(FrameError::TooManyCells(np));
    }
    let mut patches = Vec::with_capacity(np as usize);
    for _ in 0..np {
        let k = count(r, "SNAP patch size")?;
        patches.push(read_f64s(r, components * k, "SNAP patch")?);
    }
    Ok(FieldValues { internal, patches })
}

fn put_field(b: &mut Buf, f: &FieldValues, components: usize) {
    b.u64((f.internal.len() / components) as u64);
    b.f64s(&f.internal);
    b.u64(f.patches.len() as u64);
    for p in &f.patches {
        b.u64((p.len() / components) as u64);
        b.f64s(p);
    }
}

/// Write a SAVE frame.
pub fn write_save<W: Write>(w: &mut W) -> io::Result<()> {
    w.write_all(&MAGIC_SAVE.to_le_bytes())?;
    w.flush()
}

/// Read a SNAP frame of a mesh of `cells` cells (counts beyond 6 faces per cell are refused
/// before anything is allocated).
pub fn read_snapshot<R: Read>(r: &mut R, cells: usize) -> Result<Snapshot, FrameError> {
    expect_magic(r, MAGIC_SNAP, "SNAP")?;
    let time_index = read_u64(r, "SNAP time index")?;
    let time = read_f64(r, "SNAP time")?;
    let max = 6 * cells as u64 + 6;
    Ok(Snapshot {
        time_index,
        time,
        u: read_field(r, 3, max)?,
        p: read_field(r, 1, max)?,
        phi: read_field(r, 1, max)?,
        phi_processor: read_field(r, 1, max)?,
    })
}

/// The bytes of a SNAP or LOAD frame (`magic`) of `s`.
fn snapshot_bytes(magic: u32, s: &Snapshot) -> Buf {
    let values: usize = [&s.u, &s.p, &s.phi, &s.phi_processor]
        .iter()
        .map(|f| f.internal.len() + f.patches.iter().map(Vec::len).sum::<usize>())
        .sum();
    let mut b = Buf::with_capacity(8 * values + 4096);
    b.u32(magic);
    b.u64(s.time_index);
    b.f64(s.time);
    put_field(&mut b, &s.u, 3);
    put_field(&mut b, &s.p, 1);
    put_field(&mut b, &s.phi, 1);
    put_field(&mut b, &s.phi_processor, 1);
    b
}

/// Write a LOAD frame putting `s` back.
pub fn write_load<W: Write>(w: &mut W, s: &Snapshot) -> io::Result<()> {
    w.write_all(&snapshot_bytes(MAGIC_LOAD, s).0)?;
    w.flush()
}

/// Write a SNAP frame (tests play the solver).
pub fn write_snapshot<W: Write>(w: &mut W, s: &Snapshot) -> io::Result<()> {
    w.write_all(&snapshot_bytes(MAGIC_SNAP, s).0)?;
    w.flush()
}

fn io_err(what: &'static str) -> impl FnOnce(io::Error) -> FrameError {
    move |e| {
        if e.kind() == io::ErrorKind::UnexpectedEof {
            FrameError::Closed { what }
        } else {
            FrameError::Io { what, source: e }
        }
    }
}

fn read_u32<R: Read>(r: &mut R, what: &'static str) -> Result<u32, FrameError> {
    let mut b = [0u8; 4];
    r.read_exact(&mut b).map_err(io_err(what))?;
    Ok(u32::from_le_bytes(b))
}

fn read_u64<R: Read>(r: &mut R, what: &'static str) -> Result<u64, FrameError> {
    let mut b = [0u8; 8];
    r.read_exact(&mut b).map_err(io_err(what))?;
    Ok(u64::from_le_bytes(b))
}

fn read_f64<R: Read>(r: &mut R, what: &'static str) -> Result<f64, FrameError> {
    Ok(f64::from_bits(read_u64(r, what)?))
}

fn read_count<R: Read>(r: &mut R, what: &'static str) -> Result<u64, FrameError> {
    let n = read_u64(r, what)?;
    if n > MAX_CELLS {
        return Err(FrameError::TooManyCells(n));
    }
    Ok(n)
}

/// Reads `len` f64 with a single `read_exact`.
fn read_f64s<R: Read>(r: &mut R, len: usize, what: &'static str) -> Result<Vec<f64>, FrameError> {
    let mut v = vec![0.0f64; len];
    r.read_exact(bytemuck::cast_slice_mut(&mut v))
        .map_err(io_err(what))?;
    Ok(v)
}

/// Reads `len` interleaved vectors.
fn read_vectors<R: Read>(
    r: &mut R,
    len: usize,
    what: &'static str,
) -> Result<Vec<Vector3<f64>>, FrameError> {
    let flat = read_f64s(r, 3 * len, what)?;
    Ok(flat
        .chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect())
}

fn expect_magic<R: Read>(r: &mut R, magic: u32, name: &'static str) -> Result<(), FrameError> {
    let found = read_u32(r, name)?;
    if found != magic {
        return Err(FrameError::BadMagic {
            expected: name,
            found,
        });
    }
    Ok(())
}

fn check_cells(expected: Option<usize>, found: u64) -> Result<usize, FrameError> {
    match expected {
        Some(e) if e as u64 != found => Err(FrameError::CellCount {
            expected: e as u64,
            found,
        }),
        _ => Ok(found as usize),
    }
}

/// Output buffer of one frame, sent with a single `write_all`.
struct Buf(Vec<u8>);

impl Buf {
    fn with_capacity(bytes: usize) -> Buf {
        Buf(Vec::with_capacity(bytes))
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        self.0.extend_from_slice(bytemuck::cast_slice(v));
    }
    fn vectors(&mut self, v: &[Vector3<f64>]) {
        self.0.reserve(24 * v.len());
        for x in v {
            self.f64s(x.as_slice());
        }
    }
}

/// Size in bytes of a MESH frame for `ncells` cells.
pub fn mesh_frame_len(ncells: usize) -> usize {
    12 + 32 * ncells
}

/// Size in bytes of an INPUT frame for `ncells` cells.
pub fn input_frame_len(ncells: usize) -> usize {
    36 + 48 * ncells
}

/// Size in bytes of an OUTPUT frame for `ncells` cells.
pub fn output_frame_len(ncells: usize) -> usize {
    44 + 56 * ncells
}

/// Reads the MESH frame (driver side).
pub fn read_mesh<R: Read>(r: &mut R) -> Result<MeshFrame, FrameError> {
    expect_magic(r, MAGIC_MESH, "MESH")?;
    let n = read_count(r, "MESH ncells")? as usize;
    let centres = read_vectors(r, n, "MESH centres")?;
    let volumes = read_f64s(r, n, "MESH volumes")?;
    Ok(MeshFrame { centres, volumes })
}

/// Writes a MESH frame (solver side; tests).
pub fn write_mesh<W: Write>(w: &mut W, mesh: &MeshFrame) -> io::Result<()> {
    assert_eq!(mesh.centres.len(), mesh.volumes.len());
    let mut b = Buf::with_capacity(mesh_frame_len(mesh.volumes.len()));
    b.u32(MAGIC_MESH);
    b.u64(mesh.volumes.len() as u64);
    b.vectors(&mesh.centres);
    b.f64s(&mesh.volumes);
    w.write_all(&b.0)?;
    w.flush()
}

/// Writes an INPUT frame (driver side). All arrays must have the same cell count
/// (`up` one vector per cell); a mismatch is a caller bug and panics.
pub fn write_input<W: Write>(w: &mut W, f: &InputFrame<'_>) -> io::Result<()> {
    let n = f.n.len();
    assert!(
        f.n_old.len() == n && f.ksl.len() == n && f.up.len() == n,
        "INPUT arrays of different lengths"
    );
    let mut b = Buf::with_capacity(input_frame_len(n));
    b.u32(MAGIC_INPUT);
    b.u64(f.step);
    b.f64(f.time);
    b.f64(f.dt);
    b.u64(n as u64);
    b.f64s(f.n);
    b.f64s(f.n_old);
    b.f64s(f.ksl);
    b.vectors(f.up);
    w.write_all(&b.0)?;
    w.flush()
}

/// Writes the END frame (driver side).
pub fn write_end<W: Write>(w: &mut W) -> io::Result<()> {
    w.write_all(&MAGIC_END.to_le_bytes())?;
    w.flush()
}

/// Reads the next INPUT or END frame (solver side; tests). `ncells` checks the cell count.
pub fn read_driver_frame<R: Read>(
    r: &mut R,
    ncells: Option<usize>,
) -> Result<DriverFrame, FrameError> {
    let magic = read_u32(r, "frame magic")?;
    match magic {
        MAGIC_END => Ok(DriverFrame::End),
        MAGIC_INPUT => {
            let step = read_u64(r, "INPUT step")?;
            let time = read_f64(r, "INPUT time")?;
            let dt = read_f64(r, "INPUT dt")?;
            let n = check_cells(ncells, read_count(r, "INPUT ncells")?)?;
            Ok(DriverFrame::Input(OwnedInputFrame {
                step,
                time,
                dt,
                n: read_f64s(r, n, "INPUT n")?,
                n_old: read_f64s(r, n, "INPUT nOld")?,
                ksl: read_f64s(r, n, "INPUT Ksl")?,
                up: read_vectors(r, n, "INPUT Up")?,
            }))
        }
        found => Err(FrameError::BadMagic {
            expected: "IPUT or END!",
            found,
        }),
    }
}

/// Writes an OUTPUT frame (solver side; tests).
pub fn write_output<W: Write>(w: &mut W, f: &OutputFrame) -> io::Result<()> {
    let n = f.pressure.len();
    assert!(
        f.velocity.len() == n && f.pressure_gradient.len() == n,
        "OUTPUT arrays of different lengths"
    );
    let mut b = Buf::with_capacity(output_frame_len(n));
    b.u32(MAGIC_OUTPUT);
    b.u64(f.step);
    b.f64(f.time);
    b.u64(n as u64);
    b.vectors(&f.velocity);
    b.f64s(&f.pressure);
    b.vectors(&f.pressure_gradient);
    b.f64(f.continuity_error);
    b.f64(f.max_courant);
    w.write_all(&b.0)?;
    w.flush()
}

/// Reads an OUTPUT frame (driver side) into `out` (its arrays are replaced). `ncells` checks
/// the cell count.
pub fn read_output<R: Read>(
    r: &mut R,
    ncells: Option<usize>,
    out: &mut OutputFrame,
) -> Result<(), FrameError> {
    expect_magic(r, MAGIC_OUTPUT, "OUTP")?;
    out.step = read_u64(r, "OUTPUT step")?;
    out.time = read_f64(r, "OUTPUT time")?;
    let n = check_cells(ncells, read_count(r, "OUTPUT ncells")?)?;
    out.velocity = read_vectors(r, n, "OUTPUT U")?;
    out.pressure = read_f64s(r, n, "OUTPUT p")?;
    out.pressure_gradient = read_vectors(r, n, "OUTPUT grad p")?;
    out.continuity_error = read_f64(r, "OUTPUT continuity error")?;
    out.max_courant = read_f64(r, "OUTPUT Courant number")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs::OpenOptions;
    use std::io::Cursor;

    fn mesh(n: usize) -> MeshFrame {
        MeshFrame {
            centres: (0..n)
                .map(|i| Vector3::new(i as f64, -(i as f64), 0.5 + i as f64))
                .collect(),
            volumes: (0..n).map(|i| 1e-9 * (i + 1) as f64).collect(),
        }
    }

    fn output(n: usize) -> OutputFrame {
        OutputFrame {
            step: 7,
            time: 0.125,
            velocity: (0..n).map(|i| Vector3::new(0.1, 0.2, i as f64)).collect(),
            pressure: (0..n).map(|i| -3.5 * i as f64).collect(),
            pressure_gradient: (0..n)
                .map(|i| Vector3::new(i as f64, 1e-300, -0.0))
                .collect(),
            continuity_error: 1.5e-19,
            max_courant: 0.25,
        }
    }

    #[test]
    fn byte_layout_matches_frames_md() {
        // MESH for one cell: magic "MESH", ncells 1, centre (1, 2, 3), volume 4.
        let mut b = Vec::new();
        write_mesh(
            &mut b,
            &MeshFrame {
                centres: vec![Vector3::new(1.0, 2.0, 3.0)],
                volumes: vec![4.0],
            },
        )
        .unwrap();
        assert_eq!(&b[0..4], b"MESH");
        assert_eq!(&b[4..12], &1u64.to_le_bytes());
        assert_eq!(&b[12..20], &1.0f64.to_le_bytes());
        assert_eq!(&b[28..36], &3.0f64.to_le_bytes());
        assert_eq!(&b[36..44], &4.0f64.to_le_bytes());
        assert_eq!(b.len(), mesh_frame_len(1));
        let mut e = Vec::new();
        write_end(&mut e).unwrap();
        assert_eq!(&e, b"END!");
        let mut i = Vec::new();
        let up = [Vector3::new(0.0, 0.0, 0.0)];
        write_input(
            &mut i,
            &InputFrame {
                step: 1,
                time: 0.0,
                dt: 1.0,
                n: &[1.0],
                n_old: &[1.0],
                ksl: &[0.0],
                up: &up,
            },
        )
        .unwrap();
        assert_eq!(&i[0..4], b"IPUT");
        assert_eq!(i.len(), input_frame_len(1));
        let mut o = Vec::new();
        write_output(&mut o, &output(1)).unwrap();
        assert_eq!(&o[0..4], b"OUTP");
        assert_eq!(o.len(), output_frame_len(1));
    }

    #[test]
    fn snapshots_round_trip_and_refuse_absurd_counts() {
        let s = Snapshot {
            time_index: 12,
            time: 1.5e-3,
            u: FieldValues {
                internal: vec![1.0, -0.0, f64::MIN_POSITIVE, 4.0, 5.0, 6.0],
                patches: vec![vec![], vec![7.0, 8.0, 9.0]],
            },
            p: FieldValues {
                internal: vec![0.1, 0.2],
                patches: vec![vec![0.3]],
            },
            phi: FieldValues {
                internal: vec![1e-9],
                patches: vec![vec![2e-9, 3e-9], vec![]],
            },
            phi_processor: FieldValues {
                internal: vec![4e-9, -5e-9],
                patches: vec![],
            },
        };
        let mut b = Vec::new();
        write_snapshot(&mut b, &s).unwrap();
        assert_eq!(read_snapshot(&mut &b[..], 2).unwrap(), s);
        let mut l = Vec::new();
        write_load(&mut l, &s).unwrap();
        assert_eq!(&l[..4], &MAGIC_LOAD.to_le_bytes());
        assert_eq!(&l[4..], &b[4..], "LOAD carries the SNAP payload");
        // A field count beyond 6 faces per cell is refused before it is read.
        let mut bad = b.clone();
        bad[20..28].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(read_snapshot(&mut &bad[..], 2).is_err());
        // Cut short.
        assert!(read_snapshot(&mut &b[..b.len() - 3], 2).is_err());
    }

    #[test]
    fn round_trip_in_memory() {
        let m = mesh(5);
        let mut b = Vec::new();
        write_mesh(&mut b, &m).unwrap();
        assert_eq!(read_mesh(&mut Cursor::new(&b)).unwrap(), m);

        let n = vec![0.4, 0.5, 0.6, 0.7, 1.0];
        let n_old = vec![0.41, 0.5, 0.6, 0.7, 1.0];
        let ksl = vec![90.0, 80.0, 70.0, 60.0, 0.0];
        let up: Vec<_> = (0..5).map(|i| Vector3::new(0.0, i as f64, -1e-3)).collect();
        let frame = InputFrame {
            step: 3,
            time: 3e-5,
            dt: 1e-5,
            n: &n,
            n_old: &n_old,
            ksl: &ksl,
            up: &up,
        };
        let mut b = Vec::new();
        write_input(&mut b, &frame).unwrap();
        write_end(&mut b).unwrap();
        let mut c = Cursor::new(&b);
        let DriverFrame::Input(got) = read_driver_frame(&mut c, Some(5)).unwrap() else {
            panic!("expected INPUT");
        };
        assert_eq!((got.step, got.time, got.dt), (3, 3e-5, 1e-5));
        assert_eq!((got.n, got.n_old, got.ksl, got.up), (n, n_old, ksl, up));
        assert_eq!(
            read_driver_frame(&mut c, Some(5)).unwrap(),
            DriverFrame::End
        );

        let o = output(5);
        let mut b = Vec::new();
        write_output(&mut b, &o).unwrap();
        let mut got = OutputFrame::default();
        read_output(&mut Cursor::new(&b), Some(5), &mut got).unwrap();
        // Bit-exact, including -0.0 and subnormal-range values.
        assert_eq!(got, o);
        assert!(got.pressure_gradient[0].z.is_sign_negative());
    }

    #[test]
    fn malformed_frames_are_reported() {
        let mut b = Vec::new();
        write_output(&mut b, &output(3)).unwrap();
        let mut got = OutputFrame::default();
        // Wrong cell count.
        let e = read_output(&mut Cursor::new(&b), Some(4), &mut got).unwrap_err();
        assert!(
            matches!(
                e,
                FrameError::CellCount {
                    expected: 4,
                    found: 3
                }
            ),
            "{e}"
        );
        // Truncated frame.
        let e = read_output(&mut Cursor::new(&b[..b.len() - 1]), Some(3), &mut got).unwrap_err();
        assert!(matches!(e, FrameError::Closed { .. }), "{e}");
        // Bad magic.
        let e = read_mesh(&mut Cursor::new(&b)).unwrap_err();
        assert!(
            matches!(
                e,
                FrameError::BadMagic {
                    found: MAGIC_OUTPUT,
                    ..
                }
            ),
            "{e}"
        );
        // Huge count in a corrupt header.
        let mut h = MAGIC_MESH.to_le_bytes().to_vec();
        h.extend_from_slice(&u64::MAX.to_le_bytes());
        let e = read_mesh(&mut Cursor::new(&h)).unwrap_err();
        assert!(matches!(e, FrameError::TooManyCells(_)), "{e}");
        // Empty input between frames.
        let e = read_driver_frame(&mut Cursor::new(&[][..]), None).unwrap_err();
        assert!(matches!(e, FrameError::Closed { .. }), "{e}");
    }

    #[test]
    fn round_trip_through_a_real_fifo() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("frames");
        nix::unistd::mkfifo(&path, nix::sys::stat::Mode::S_IRWXU).unwrap();
        // Larger than the 64 KiB pipe buffer, so that reader and writer interleave.
        let n = 3000;
        let o = output(n);
        let expected = o.clone();
        let writer_path = path.clone();
        let writer = std::thread::spawn(move || {
            let mut w = OpenOptions::new().write(true).open(&writer_path).unwrap();
            for step in 0..3 {
                let mut f = o.clone();
                f.step = step;
                write_output(&mut w, &f).unwrap();
            }
            // Dropping `w` closes the pipe.
        });
        let mut r = OpenOptions::new().read(true).open(&path).unwrap();
        let mut got = OutputFrame::default();
        for step in 0..3 {
            read_output(&mut r, Some(n), &mut got).unwrap();
            assert_eq!(got.step, step);
            assert_eq!(got.pressure, expected.pressure);
            assert_eq!(got.velocity, expected.velocity);
        }
        writer.join().unwrap();
        // The writer is gone: the next read sees a closed pipe.
        let e = read_output(&mut r, Some(n), &mut got).unwrap_err();
        assert!(matches!(e, FrameError::Closed { .. }), "{e}");
    }
}
