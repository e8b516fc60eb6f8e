//! Binary frames exchanged with the YADE worker (yade_scripts/worker.py).
//!
//! Owns the byte layout of the protocol; all numbers are little endian and every frame
//! starts with a 4-byte ASCII magic (read as a u32). The layouts are listed in the
//! worker's docstring and in yade_scripts/README.md; a change here must be mirrored there.
//! To add a command, give it a magic, an encoder here and a branch in the worker's
//! `serve` loop.

use nalgebra::Vector3;

use crate::backends::{ContactForce, DemStats};

/// Worker → driver: scene built (`u64 nparticles` follows).
pub const MAGIC_READY: [u8; 4] = *b"YRDY";
/// Driver → worker: run steps.
pub const MAGIC_STEP: [u8; 4] = *b"STEP";
/// Worker → driver: state after a STEP.
pub const MAGIC_STATE: [u8; 4] = *b"STAT";
/// Driver → worker: exit.
pub const MAGIC_QUIT: [u8; 4] = *b"QUIT";
/// Driver → worker: enable or disable a wall (`u64 wall`, `u32 enabled` follow).
pub const MAGIC_WALL: [u8; 4] = *b"WALL";
/// Worker → driver: the wall command was carried out (`u32 status`, 0 = done, follows).
pub const MAGIC_WALL_DONE: [u8; 4] = *b"WACK";

/// Driver → worker: send the state for a checkpoint.
pub const MAGIC_SAVE: [u8; 4] = *b"SAVE";
/// Worker → driver: the checkpoint (`u64 len_scene`, `u64 len_extra`, then the bytes).
pub const MAGIC_SAVED: [u8; 4] = *b"SAVD";
/// Driver → worker: load a checkpoint (`u64 len_scene`, `u64 len_extra`, the bytes).
pub const MAGIC_LOAD: [u8; 4] = *b"LOAD";
/// Worker → driver: the checkpoint is loaded (`u64 iter`, `f64 time` follow).
pub const MAGIC_LOADED: [u8; 4] = *b"LDED";

/// STEP flag: 3N f64 external forces follow the header.
pub const FLAG_FORCES: u32 = 1;
/// STEP flag: the STATE reply carries the contact list.
pub const FLAG_CONTACTS: u32 = 2;
/// STEP flag: the STATE reply carries the angular velocities (3N f64 after the
/// statistics block, before the contact list).
pub const FLAG_ANGULAR: u32 = 4;

/// Bytes of the READY frame.
pub const READY_LEN: usize = 12;
/// Bytes of the STATE header: magic, iter, time, N.
pub const STATE_HEAD_LEN: usize = 28;
/// Bytes of the STATE statistics block after positions and velocities.
pub const STATE_STATS_LEN: usize = 32;
/// Bytes of one contact record.
pub const CONTACT_LEN: usize = 24;
/// Bytes of the WACK frame.
pub const WALL_DONE_LEN: usize = 8;
/// Bytes of the SAVD header (magic and the two lengths).
pub const SAVED_HEAD_LEN: usize = 20;
/// Bytes of the LDED frame.
pub const LOADED_LEN: usize = 20;

/// A frame that does not match the protocol.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameError(pub String);

/// Encode a STEP command. `forces` (one per particle) are sent when given; `contacts`,
/// `angular`: what the STATE reply is to carry besides the state.
pub fn encode_step(
    nsteps: u64,
    forces: Option<&[Vector3<f64>]>,
    contacts: bool,
    angular: bool,
) -> Vec<u8> {
    let n = forces.map_or(0, <[_]>::len);
    let mut out = Vec::with_capacity(16 + 24 * n);
    out.extend_from_slice(&MAGIC_STEP);
    out.extend_from_slice(&nsteps.to_le_bytes());
    let mut flags = 0;
    if forces.is_some() {
        flags |= FLAG_FORCES;
    }
    if contacts {
        flags |= FLAG_CONTACTS;
    }
    if angular {
        flags |= FLAG_ANGULAR;
    }
    out.extend_from_slice(&flags.to_le_bytes());
    for f in forces.unwrap_or(&[]) {
        for c in f.iter() {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
    out
}

/// Encode a WALL command.
pub fn encode_wall(wall: u64, enabled: bool) -> Vec<u8> {
    let mut out = Vec::with_capacity(16);
    out.extend_from_slice(&MAGIC_WALL);
    out.extend_from_slice(&wall.to_le_bytes());
    out.extend_from_slice(&u32::from(enabled).to_le_bytes());
    out
}

/// Decode the WACK frame: the worker's status (0 = done).
pub fn decode_wall_done(b: &[u8; WALL_DONE_LEN]) -> Result<u32, FrameError> {
    check_magic(b, MAGIC_WALL_DONE)?;
    Ok(u32::from_le_bytes(b[4..8].try_into().expect("4 bytes")))
}

/// Encode the SAVE command.
pub fn encode_save() -> Vec<u8> {
    MAGIC_SAVE.to_vec()
}

/// Decode the SAVD header: the lengths of YADE's scene and of the worker's own state.
pub fn decode_saved_head(b: &[u8; SAVED_HEAD_LEN]) -> Result<(u64, u64), FrameError> {
    check_magic(b, MAGIC_SAVED)?;
    Ok((u64_at(b, 4), u64_at(b, 12)))
}

/// Encode a LOAD command carrying what SAVD returned.
pub fn encode_load(scene: &[u8], extra: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(20 + scene.len() + extra.len());
    out.extend_from_slice(&MAGIC_LOAD);
    out.extend_from_slice(&(scene.len() as u64).to_le_bytes());
    out.extend_from_slice(&(extra.len() as u64).to_le_bytes());
    out.extend_from_slice(scene);
    out.extend_from_slice(extra);
    out
}

/// Decode the LDED frame: the iteration and time of the loaded scene.
pub fn decode_loaded(b: &[u8; LOADED_LEN]) -> Result<(u64, f64), FrameError> {
    check_magic(b, MAGIC_LOADED)?;
    Ok((u64_at(b, 4), f64_at(b, 12)))
}

/// Encode the QUIT command.
pub fn encode_quit() -> Vec<u8> {
    MAGIC_QUIT.to_vec()
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    f64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

fn check_magic(b: &[u8], magic: [u8; 4]) -> Result<(), FrameError> {
    if b[..4] != magic {
        return Err(FrameError(format!(
            "expected frame {:?}, got bytes {:?}",
            String::from_utf8_lossy(&magic),
            &b[..4]
        )));
    }
    Ok(())
}

/// Decode the READY frame: the worker's particle count.
pub fn decode_ready(b: &[u8; READY_LEN]) -> Result<u64, FrameError> {
    check_magic(b, MAGIC_READY)?;
    Ok(u64_at(b, 4))
}

/// Header of a STATE frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateHead {
    pub iter: u64,
    pub time: f64,
    pub particles: u64,
}

/// Decode the STATE header.
pub fn decode_state_head(b: &[u8; STATE_HEAD_LEN]) -> Result<StateHead, FrameError> {
    check_magic(b, MAGIC_STATE)?;
    Ok(StateHead {
        iter: u64_at(b, 4),
        time: f64_at(b, 12),
        particles: u64_at(b, 20),
    })
}

/// Decode `out.len()` vectors from `3 * out.len()` little-endian f64.
pub fn decode_vectors(b: &[u8], out: &mut [Vector3<f64>]) {
    assert_eq!(b.len(), 24 * out.len());
    for (v, chunk) in out.iter_mut().zip(b.chunks_exact(24)) {
        *v = Vector3::new(f64_at(chunk, 0), f64_at(chunk, 8), f64_at(chunk, 16));
    }
}

/// Decode the statistics block of a STATE frame.
pub fn decode_stats(b: &[u8; STATE_STATS_LEN]) -> DemStats {
    DemStats {
        max_contact_force: f64_at(b, 0),
        max_unbalanced_force: f64_at(b, 8),
        contacts: u64_at(b, 16) as usize,
        kinetic_energy: f64_at(b, 24),
    }
}

/// Decode `b.len() / 24` contact records.
pub fn decode_contacts(b: &[u8]) -> Vec<ContactForce> {
    b.chunks_exact(CONTACT_LEN)
        .map(|c| ContactForce {
            a: u64_at(c, 0) as usize,
            b: u64_at(c, 8) as usize,
            normal_force: f64_at(c, 16),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_frame_layout() {
        let f = [Vector3::new(1.0, 2.0, 3.0)];
        let b = encode_step(7, Some(&f), true, false);
        assert_eq!(&b[..4], b"STEP");
        assert_eq!(u64_at(&b, 4), 7);
        assert_eq!(u32::from_le_bytes(b[12..16].try_into().unwrap()), 3);
        assert_eq!(f64_at(&b, 16), 1.0);
        assert_eq!(f64_at(&b, 32), 3.0);
        assert_eq!(b.len(), 40);
        let b = encode_step(1, None, false, false);
        assert_eq!(b.len(), 16);
        assert_eq!(u32::from_le_bytes(b[12..16].try_into().unwrap()), 0);
        let b = encode_step(0, None, false, true);
        assert_eq!(
            u32::from_le_bytes(b[12..16].try_into().unwrap()),
            FLAG_ANGULAR
        );
        let w = encode_wall(3, true);
        assert_eq!((&w[..4], u64_at(&w, 4), w.len()), (&b"WALL"[..], 3, 16));
        assert_eq!(u32::from_le_bytes(w[12..16].try_into().unwrap()), 1);
    }

    #[test]
    fn checkpoint_frames_layout_and_bad_magic() {
        assert_eq!(encode_save(), b"SAVE");
        let l = encode_load(b"scene", b"{}");
        assert_eq!(&l[..4], b"LOAD");
        assert_eq!((u64_at(&l, 4), u64_at(&l, 12)), (5, 2));
        assert_eq!(&l[20..], b"scene{}");
        let mut h = [0u8; SAVED_HEAD_LEN];
        h[..4].copy_from_slice(b"SAVD");
        h[4..12].copy_from_slice(&7u64.to_le_bytes());
        h[12..20].copy_from_slice(&9u64.to_le_bytes());
        assert_eq!(decode_saved_head(&h), Ok((7, 9)));
        h[..4].copy_from_slice(b"STAT");
        assert!(decode_saved_head(&h).is_err());
        let mut d = [0u8; LOADED_LEN];
        d[..4].copy_from_slice(b"LDED");
        d[4..12].copy_from_slice(&42u64.to_le_bytes());
        d[12..20].copy_from_slice(&0.25f64.to_le_bytes());
        assert_eq!(decode_loaded(&d), Ok((42, 0.25)));
        d[0] = b'X';
        assert!(decode_loaded(&d).is_err());
    }

    #[test]
    fn state_head_roundtrip_and_bad_magic() {
        let mut b = [0u8; STATE_HEAD_LEN];
        b[..4].copy_from_slice(b"STAT");
        b[4..12].copy_from_slice(&5u64.to_le_bytes());
        b[12..20].copy_from_slice(&0.25f64.to_le_bytes());
        b[20..28].copy_from_slice(&2u64.to_le_bytes());
        let h = decode_state_head(&b).unwrap();
        assert_eq!(
            h,
            StateHead {
                iter: 5,
                time: 0.25,
                particles: 2
            }
        );
        b[0] = b'X';
        assert!(decode_state_head(&b).is_err());
    }
}
