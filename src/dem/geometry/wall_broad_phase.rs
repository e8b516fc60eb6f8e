//! Broad phase for walls: the (particle, wall part) pairs that may touch before the next
//! rebuild, found on a cell grid of the parts' bounding boxes.
//!
//! Rebuilt together with the particle Verlet list ([`super::broad_phase`]), i.e. when
//! some particle has moved more than skin/2: a part farther than r + skin from a centre
//! at the build stays farther than r + skin/2 until the next one, so it cannot be touched
//! unseen (walls are at rest). At a build, every bounded part is entered into the cells
//! of a grid over the particles' bounding box that its box, grown by r_max + skin,
//! overlaps (parts away from the particles enter no cell at all); each particle then
//! tests the parts listed in its own cell, and every unbounded part (planes), with the
//! exact distance of the part, kept when below r + skin. The cost of a build is
//! O(N + cells covered by parts near the particles + N × planes), independent of the
//! number of walls away from the particles; a step visits only the listed pairs. Fixed
//! particles are never paired with walls. Pairs are sorted by (particle, part), the
//! order of the persistent wall contacts.

use nalgebra::Vector3;

use super::walls::WallSet;

/// Candidate (particle, part) pairs on a grid of part bounds.
#[derive(Debug, Clone, Default)]
pub struct WallBroadPhase {
    skin: f64,
    pairs: Vec<(u32, u32)>,
    unbounded: Vec<u32>,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    ranges: Vec<(u32, [usize; 3], [usize; 3])>,
    scratch: Vec<u32>,
}

impl WallBroadPhase {
    /// `skin` [m]: the Verlet skin of the particle list.
    pub fn new(skin: f64) -> Self {
        WallBroadPhase {
            skin,
            ..Default::default()
        }
    }

    /// Candidate pairs (particle, scene part), sorted.
    pub fn pairs(&self) -> &[(u32, u32)] {
        &self.pairs
    }

    /// Rebuild the pairs for the current positions.
    pub fn build(
        &mut self,
        walls: &WallSet,
        position: &[Vector3<f64>],
        radius: &[f64],
        fixed: &[bool],
    ) {
        self.pairs.clear();
        let n = position.len();
        if n == 0 || walls.parts() == 0 {
            return;
        }
        let mut lo = position[0];
        let mut hi = position[0];
        for x in position {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        let rmax = radius.iter().cloned().fold(0.0, f64::max);
        let reach = rmax + self.skin;
        let (dims, h) =
            super::cell_grid::dims(hi - lo, (2.0 * rmax + self.skin).max(f64::MIN_POSITIVE), n);
        let ncell = dims[0] * dims[1] * dims[2];
        let index = |c: [usize; 3]| c[0] + dims[0] * (c[1] + dims[1] * c[2]);
        // Cell range of each bounded part near the particles.
        self.unbounded.clear();
        self.ranges.clear();
        for part in 0..walls.parts() {
            let Some(b) = walls.bounds(part) else {
                self.unbounded.push(part as u32);
                continue;
            };
            let (bmin, bmax) = (b.min.add_scalar(-reach), b.max.add_scalar(reach));
            if (0..3).any(|a| bmax[a] < lo[a] || bmin[a] > hi[a]) {
                continue;
            }
            let mut c0 = [0usize; 3];
            let mut c1 = [0usize; 3];
            for a in 0..3 {
                let f0 = ((bmin[a] - lo[a]) / h).floor().max(0.0);
                let f1 = ((bmax[a] - lo[a]) / h).floor().max(0.0);
                c0[a] = (f0 as usize).min(dims[a] - 1);
                c1[a] = (f1 as usize).min(dims[a] - 1);
            }
            self.ranges.push((part as u32, c0, c1));
        }
        // Counting sort of the parts into cells (in part order within a cell).
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        for &(_, c0, c1) in &self.ranges {
            for z in c0[2]..=c1[2] {
                for y in c0[1]..=c1[1] {
                    for x in c0[0]..=c1[0] {
                        self.cell_start[index([x, y, z]) + 1] += 1;
                    }
                }
            }
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(self.cell_start[ncell] as usize, 0);
        let mut fill: Vec<u32> = self.cell_start[..ncell].to_vec();
        for &(part, c0, c1) in &self.ranges {
            for z in c0[2]..=c1[2] {
                for y in c0[1]..=c1[1] {
                    for x in c0[0]..=c1[0] {
                        let id = index([x, y, z]);
                        self.cell_items[fill[id] as usize] = part;
                        fill[id] += 1;
                    }
                }
            }
        }
        for i in 0..n {
            if fixed[i] {
                continue;
            }
            let x = &position[i];
            let mut c = [0usize; 3];
            for a in 0..3 {
                c[a] = (((x[a] - lo[a]) / h) as usize).min(dims[a] - 1);
            }
            let id = index(c);
            let (s, e) = (
                self.cell_start[id] as usize,
                self.cell_start[id + 1] as usize,
            );
            self.scratch.clear();
            let limit = radius[i] + self.skin;
            for &part in self.cell_items[s..e].iter().chain(&self.unbounded) {
                if walls.distance(part as usize, x) < limit {
                    self.scratch.push(part);
                }
            }
            self.scratch.sort_unstable();
            self.pairs
                .extend(self.scratch.iter().map(|&part| (i as u32, part)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::setup::{BoxFace, Wall, WallShape};
    use rand::{Rng, SeedableRng};

    #[test]
    fn finds_the_same_pairs_as_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let v = Vector3::new;
        let mut walls = vec![
            Wall::new(
                WallShape::Plane {
                    point: v(0.0, 0.0, 0.0),
                    normal: v(0.0, 0.0, 1.0),
                },
                0,
            ),
            Wall::new(
                WallShape::Box {
                    min: v(0.0, 0.0, 0.0),
                    max: v(1.0, 1.0, 1.0),
                    open: vec![BoxFace::Zmax],
                },
                0,
            ),
            Wall::new(
                WallShape::Cylinder {
                    start: v(0.5, 0.5, 0.2),
                    end: v(0.5, 0.5, 0.8),
                    radius: 0.2,
                    cap_start: true,
                    cap_end: false,
                },
                0,
            ),
            Wall::new(
                WallShape::Block {
                    min: v(0.7, 0.1, 0.1),
                    max: v(0.9, 0.3, 0.3),
                },
                0,
            ),
        ];
        // small facets scattered inside and far away
        for k in 0..40 {
            let o = if k % 2 == 0 {
                v(rng.gen(), rng.gen(), rng.gen())
            } else {
                v(10.0 + rng.gen::<f64>(), 5.0, -3.0)
            };
            walls.push(Wall::new(
                WallShape::Facet {
                    vertices: vec![o, o + v(0.1, 0.0, 0.0), o + v(0.0, 0.08, 0.02)],
                    one_sided: false,
                },
                0,
            ));
        }
        let set = WallSet::new(&walls);
        let n = 500;
        let pos: Vec<_> = (0..n).map(|_| v(rng.gen(), rng.gen(), rng.gen())).collect();
        let rad: Vec<f64> = (0..n).map(|_| 0.01 + 0.02 * rng.gen::<f64>()).collect();
        let mut fixed = vec![false; n];
        fixed[3] = true;
        let skin = 0.004;
        let mut bp = WallBroadPhase::new(skin);
        bp.build(&set, &pos, &rad, &fixed);
        let mut brute = vec![];
        for i in 0..n {
            if fixed[i] {
                continue;
            }
            for part in 0..set.parts() {
                if set.distance(part, &pos[i]) < rad[i] + skin {
                    brute.push((i as u32, part as u32));
                }
            }
        }
        assert!(brute.len() > 100, "a test with pairs: {}", brute.len());
        assert_eq!(bp.pairs(), &brute[..]);
    }
}
