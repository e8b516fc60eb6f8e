//! The cell grid shared by the broad phases: cells of at least the interaction reach over
//! the particles' bounding box, no more than about four per particle.

use nalgebra::Vector3;

/// Cells along each axis and the cell size for a bounding box of size `extent` holding
/// `n` particles, starting from cells of size `h` (grown by 1.5× until the grid has at
/// most 4n + 64 cells). Any extent is accepted: a scene spread over 1e300 m, too large for
/// any finite cell, gets one cell holding everything (correct, only slow).
pub fn dims(extent: Vector3<f64>, h: f64, n: usize) -> ([usize; 3], f64) {
    // A zero reach (points without skin) still needs cells of some size.
    let mut h = if h > 0.0 { h } else { f64::MIN_POSITIVE };
    // Cells along an axis; `usize::MAX` when beyond any grid, which grows the cells.
    let along = |e: f64, h: f64| -> usize {
        let d = (e / h).floor();
        if d.is_finite() && (0.0..4.0e9).contains(&d) {
            d as usize + 1
        } else {
            usize::MAX
        }
    };
    loop {
        let dims = [along(extent.x, h), along(extent.y, h), along(extent.z, h)];
        let total = dims.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d));
        if total.is_some_and(|c| c <= 4 * n + 64) {
            return (dims, h);
        }
        if !h.is_finite() {
            return ([1, 1, 1], h);
        }
        h *= 1.5;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_are_bounded_for_any_extent() {
        let (d, h) = dims(Vector3::new(1.0, 1.0, 1.0), 0.1, 1000);
        assert_eq!(d, [11, 11, 11]);
        assert_eq!(h, 0.1);
        let (d, _) = dims(Vector3::new(1.0, 1.0, 1.0), 0.1, 2);
        assert!(d.iter().product::<usize>() <= 72);
        let (d, _) = dims(Vector3::new(1.0, 0.0, 0.0), 0.0, 10);
        assert!(d.iter().product::<usize>() <= 104);
        for e in [1e300, f64::MAX, f64::INFINITY] {
            let (d, _) = dims(Vector3::new(e, 0.0, e), 1e-3, 10);
            assert!(d.iter().product::<usize>() <= 104, "{e}: {d:?}");
        }
    }
}
