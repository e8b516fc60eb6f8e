//! Particles at one time as VTK poly data (`.vtp`): one point and one vertex cell per
//! particle, in particle order (VTK point id = particle index), with point data.

use std::path::Path;

use vtkio::model::{Attributes, IOBuffer, PolyDataPiece, VertexNumbers};

use super::atomic::write_atomic;
use super::encode::{check_len, flatten, poly_data_bytes, scalars, vectors, Role};
use super::error::VtkError;

/// The particles at one time, as plain per-particle arrays (index = particle id; every
/// array has one entry per particle). Vectors are `[x, y, z]`; a
/// `&[nalgebra::Vector3<f64>]` converts without copying via
/// `bytemuck::cast_slice::<_, [f64; 3]>(&v)`.
#[derive(Debug, Clone, Copy)]
pub struct ParticleFrame<'a> {
    /// Centres [m].
    pub positions: &'a [[f64; 3]],
    /// Radii [m] (written as `radius`, the active scalars: scale factor for sphere glyphs).
    pub radii: &'a [f64],
    /// Velocities [m/s] (`velocity`, the active vectors).
    pub velocities: &'a [[f64; 3]],
    /// Angular velocities [rad/s] (`angular_velocity`).
    pub angular_velocities: &'a [[f64; 3]],
    /// Force of the fluid on each particle [N] (`fluid_force`; zeros in a dry run).
    pub fluid_forces: &'a [[f64; 3]],
    /// Magnitude of the resultant contact force on each particle [N] (`contact_force`).
    pub contact_forces: &'a [f64],
    /// Colour band or group of each particle (`tag`).
    pub tags: &'a [u32],
    /// Whether each particle is fixed (`fixed`, 1 or 0); not written when `None`.
    pub fixed: Option<&'a [bool]>,
}

impl ParticleFrame<'_> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Every array has one entry per particle (errors name `path`).
    fn check(&self, path: &Path) -> Result<(), VtkError> {
        let n = self.len();
        let per = "particle";
        check_len(path, "radii", self.radii.len(), n, per)?;
        check_len(path, "velocities", self.velocities.len(), n, per)?;
        check_len(
            path,
            "angular_velocities",
            self.angular_velocities.len(),
            n,
            per,
        )?;
        check_len(path, "fluid_forces", self.fluid_forces.len(), n, per)?;
        check_len(path, "contact_forces", self.contact_forces.len(), n, per)?;
        check_len(path, "tags", self.tags.len(), n, per)?;
        if let Some(fixed) = self.fixed {
            check_len(path, "fixed", fixed.len(), n, per)?;
        }
        Ok(())
    }

    fn piece(&self) -> PolyDataPiece {
        let n = self.len() as u64;
        let mut point = vec![
            scalars(
                "radius",
                IOBuffer::F64(self.radii.to_vec()),
                Role::ActiveScalars,
            ),
            vectors("velocity", self.velocities, Role::ActiveVectors),
            vectors("angular_velocity", self.angular_velocities, Role::Plain),
            vectors("fluid_force", self.fluid_forces, Role::Plain),
            scalars(
                "contact_force",
                IOBuffer::F64(self.contact_forces.to_vec()),
                Role::Plain,
            ),
            scalars("tag", IOBuffer::U32(self.tags.to_vec()), Role::Plain),
        ];
        if let Some(fixed) = self.fixed {
            let flags = fixed.iter().map(|&f| u8::from(f)).collect();
            point.push(scalars("fixed", IOBuffer::U8(flags), Role::Plain));
        }
        PolyDataPiece {
            points: IOBuffer::F64(flatten(self.positions)),
            // One vertex cell per particle, so that ParaView's Points and Surface
            // representations draw the particles without a glyph.
            verts: (n > 0).then(|| VertexNumbers::XML {
                connectivity: (0..n).collect(),
                offsets: (1..=n).collect(),
            }),
            data: Attributes {
                point,
                cell: Vec::new(),
            },
            ..Default::default()
        }
    }
}

/// The XML bytes of a particle frame (`path` only names the file in errors).
pub(super) fn particles_bytes(path: &Path, frame: &ParticleFrame) -> Result<Vec<u8>, VtkError> {
    frame.check(path)?;
    poly_data_bytes(path, "yadefoam particles", frame.piece())
}

/// Write one particle frame to `path` (a `.vtp` file), replacing it atomically.
pub fn write_particles(path: &Path, frame: &ParticleFrame) -> Result<(), VtkError> {
    write_atomic(path, &particles_bytes(path, frame)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_array_of_the_wrong_length_is_named_with_the_file() {
        let pos = [[0.0; 3]; 2];
        let f = ParticleFrame {
            positions: &pos,
            radii: &[1.0, 1.0],
            velocities: &pos,
            angular_velocities: &pos,
            fluid_forces: &pos[..1],
            contact_forces: &[0.0, 0.0],
            tags: &[0, 0],
            fixed: None,
        };
        let e = particles_bytes(Path::new("run/p_000003.vtp"), &f)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "run/p_000003.vtp: `fluid_forces` has 1 values, expected 2 (one per particle)"
        );
    }

    #[test]
    fn writes_poly_data_with_every_array() {
        let pos = [[0.0, 1.0, 2.0]];
        let f = ParticleFrame {
            positions: &pos,
            radii: &[0.5],
            velocities: &pos,
            angular_velocities: &pos,
            fluid_forces: &pos,
            contact_forces: &[3.0],
            tags: &[7],
            fixed: Some(&[true]),
        };
        let text = String::from_utf8(particles_bytes(Path::new("p.vtp"), &f).unwrap()).unwrap();
        assert!(text.starts_with("<?xml"), "{text}");
        assert!(text.contains("type=\"PolyData\""), "{text}");
        for name in [
            "radius",
            "velocity",
            "angular_velocity",
            "fluid_force",
            "contact_force",
            "tag",
            "fixed",
        ] {
            assert!(text.contains(&format!("Name=\"{name}\"")), "{name}: {text}");
        }
    }
}
