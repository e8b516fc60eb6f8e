//! Hostile binary frames from porousIcoFoam (SPEC of the frames:
//! openfoam_solver/porousIcoFoam/FRAMES.md): random bytes, valid frames cut short or with
//! a byte flipped, cell counts that disagree with the mesh or exceed the limit. Every read
//! returns a frame or a `FrameError`, never panics, and never allocates for a count beyond
//! `MAX_CELLS` or the expected mesh. (The YADE worker's frames are fixed-size headers
//! checked for their magic and particle count before any array is read,
//! `backends::yade::frames`.) Seeds of failures are kept in `proptest-regressions/`.

use nalgebra::Vector3;
use proptest::prelude::*;
use yadefoam::backends::openfoam::frames::{
    read_driver_frame, read_mesh, read_output, write_output, OutputFrame, MAX_CELLS,
};

fn output(n: usize, step: u64) -> Vec<u8> {
    let f = OutputFrame {
        step,
        time: 1e-3,
        velocity: vec![Vector3::new(1.0, 2.0, 3.0); n],
        pressure: vec![4.0; n],
        pressure_gradient: vec![Vector3::zeros(); n],
        continuity_error: 0.0,
        max_courant: 0.1,
    };
    let mut b = Vec::new();
    write_output(&mut b, &f).unwrap();
    b
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(256),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let mut out = OutputFrame::default();
        let _ = read_output(&mut &bytes[..], Some(4), &mut out);
        let _ = read_output(&mut &bytes[..], None, &mut out);
        let _ = read_mesh(&mut &bytes[..]);
        let _ = read_driver_frame(&mut &bytes[..], None);
    }

    #[test]
    fn a_cut_frame_is_an_error(n in 0usize..16, cut in any::<prop::sample::Index>()) {
        let b = output(n, 7);
        let at = cut.index(b.len());
        let mut out = OutputFrame::default();
        prop_assert!(read_output(&mut &b[..at], Some(n), &mut out).is_err());
        prop_assert!(read_output(&mut &b[..], Some(n), &mut out).is_ok());
        prop_assert_eq!(out.step, 7);
    }

    #[test]
    fn a_flipped_byte_is_an_error_or_a_frame_of_the_right_size(
        n in 1usize..16,
        at in any::<prop::sample::Index>(),
        bit in 0u8..8,
    ) {
        let mut b = output(n, 3);
        let i = at.index(b.len());
        b[i] ^= 1 << bit;
        let mut out = OutputFrame::default();
        if read_output(&mut &b[..], Some(n), &mut out).is_ok() {
            // Only the values changed (a NaN or a wrong step is caught by the backend's
            // divergence and step checks, tests/openfoam_fifo.rs).
            prop_assert_eq!(out.pressure.len(), n);
            prop_assert_eq!(out.velocity.len(), n);
        }
    }

    #[test]
    fn counts_beyond_the_mesh_or_the_limit_are_refused_before_reading(
        n in 1usize..8,
        count in prop_oneof![Just(u64::MAX), Just(MAX_CELLS + 1), 0u64..64],
    ) {
        let mut b = output(n, 1);
        // The count follows magic (4), step (8) and time (8).
        b[20..28].copy_from_slice(&count.to_le_bytes());
        let mut out = OutputFrame::default();
        let r = read_output(&mut &b[..], Some(n), &mut out);
        if count != n as u64 {
            prop_assert!(r.is_err(), "count {count} accepted for {n} cells");
        }
        if count > MAX_CELLS {
            prop_assert!(read_output(&mut &b[..], None, &mut out).is_err());
        }
    }
}
