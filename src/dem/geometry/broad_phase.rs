//! Broad phase: a Verlet neighbour list built on a uniform cell grid.
//!
//! Candidate pairs are all (i < j) closer than r_i + r_j + skin. The list is rebuilt only
//! when some particle has moved more than skin/2 since the last build, so between builds
//! no pair can come into contact unseen. Building is O(N) (counting sort into cells), the
//! list is sorted by (i, j) so the persistent contacts can be matched by a merge walk.
//! The scratch buffers are reused: no allocation per step once sizes are stable.

use nalgebra::Vector3;

/// Verlet list on a cell grid.
#[derive(Debug, Clone, Default)]
pub struct BroadPhase {
    skin: f64,
    pairs: Vec<(u32, u32)>,
    reference: Vec<Vector3<f64>>,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    scratch: Vec<u32>,
    builds: u64,
}

impl BroadPhase {
    /// `skin` [m]: extra search distance (e.g. a fraction of the smallest radius).
    pub fn new(skin: f64) -> Self {
        BroadPhase {
            skin,
            ..Default::default()
        }
    }

    /// Candidate pairs (i < j), sorted.
    pub fn pairs(&self) -> &[(u32, u32)] {
        &self.pairs
    }

    /// Number of rebuilds so far.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Rebuild the list if needed. Returns true when rebuilt.
    ///
    /// The displacement test runs on the current rayon pool when `parallel`.
    pub fn update(&mut self, position: &[Vector3<f64>], radius: &[f64], parallel: bool) -> bool {
        let n = position.len();
        let lim = 0.25 * self.skin * self.skin;
        // By chunks of 256 particles, each tested whole (no branch per particle): the
        // same answer as testing one particle after another.
        let moved = |(xs, x0s): (&[Vector3<f64>], &[Vector3<f64>])| {
            let mut any = false;
            for (x, x0) in xs.iter().zip(x0s) {
                any |= (x - x0).norm_squared() > lim;
            }
            any
        };
        const CHUNK: usize = 256;
        let need = self.reference.len() != n
            || if parallel {
                use rayon::prelude::*;
                position
                    .par_chunks(CHUNK)
                    .zip(self.reference.par_chunks(CHUNK))
                    .with_min_len(16)
                    .any(moved)
            } else {
                position
                    .chunks(CHUNK)
                    .zip(self.reference.chunks(CHUNK))
                    .any(moved)
            };
        if need {
            self.build(position, radius);
        }
        need
    }

    fn build(&mut self, position: &[Vector3<f64>], radius: &[f64]) {
        self.builds += 1;
        self.pairs.clear();
        self.reference.clear();
        self.reference.extend_from_slice(position);
        let n = position.len();
        if n < 2 {
            return;
        }
        let mut lo = position[0];
        let mut hi = position[0];
        for x in position {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        let rmax = radius.iter().cloned().fold(0.0, f64::max);
        // Keep the grid no larger than ~4 cells per particle.
        let (dims, h) = super::cell_grid::dims(hi - lo, 2.0 * rmax + self.skin, n);
        let ncell = dims[0] * dims[1] * dims[2];
        let cell = |x: &Vector3<f64>| -> [usize; 3] {
            let mut c = [0usize; 3];
            for a in 0..3 {
                c[a] = (((x[a] - lo[a]) / h) as usize).min(dims[a] - 1);
            }
            c
        };
        // Counting sort of particles into cells.
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        let id = |x: &Vector3<f64>| {
            let c = cell(x);
            c[0] + dims[0] * (c[1] + dims[1] * c[2])
        };
        for x in position {
            self.cell_start[id(x) + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        {
            // The cells again (recomputed: cheaper in memory than a list of them).
            let mut fill: Vec<u32> = self.cell_start[..ncell].to_vec();
            for (i, x) in position.iter().enumerate() {
                let c = id(x);
                self.cell_items[fill[c] as usize] = i as u32;
                fill[c] += 1;
            }
        }
        for i in 0..n {
            let c = cell(&position[i]);
            self.scratch.clear();
            for dz in -1i64..=1 {
                let z = c[2] as i64 + dz;
                if z < 0 || z >= dims[2] as i64 {
                    continue;
                }
                for dy in -1i64..=1 {
                    let y = c[1] as i64 + dy;
                    if y < 0 || y >= dims[1] as i64 {
                        continue;
                    }
                    for dx in -1i64..=1 {
                        let x = c[0] as i64 + dx;
                        if x < 0 || x >= dims[0] as i64 {
                            continue;
                        }
                        let id = x as usize + dims[0] * (y as usize + dims[1] * z as usize);
                        let (s, e) = (
                            self.cell_start[id] as usize,
                            self.cell_start[id + 1] as usize,
                        );
                        for &j in &self.cell_items[s..e] {
                            if (j as usize) <= i {
                                continue;
                            }
                            let reach = radius[i] + radius[j as usize] + self.skin;
                            if (position[j as usize] - position[i]).norm_squared() < reach * reach {
                                self.scratch.push(j);
                            }
                        }
                    }
                }
            }
            self.scratch.sort_unstable();
            self.pairs
                .extend(self.scratch.iter().map(|&j| (i as u32, j)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn finds_the_same_pairs_as_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let n = 400;
        let pos: Vec<Vector3<f64>> = (0..n)
            .map(|_| Vector3::new(rng.gen::<f64>(), rng.gen::<f64>(), rng.gen::<f64>() * 0.3))
            .collect();
        let rad: Vec<f64> = (0..n).map(|_| 0.02 + 0.02 * rng.gen::<f64>()).collect();
        let skin = 0.005;
        let mut bp = BroadPhase::new(skin);
        bp.update(&pos, &rad, false);
        let mut brute = vec![];
        for i in 0..n {
            for j in i + 1..n {
                let reach = rad[i] + rad[j] + skin;
                if (pos[j] - pos[i]).norm_squared() < reach * reach {
                    brute.push((i as u32, j as u32));
                }
            }
        }
        assert_eq!(bp.pairs(), &brute[..]);
        assert!(!bp.update(&pos, &rad, false), "no motion: no rebuild");
    }
}
