//! `[[dem.walls]]`: rigid walls of the scene, one table per wall, tagged by `kind`
//! (`plane`, `facet`, `box`, `block`, `cylinder`, `spheres`, `funnel`; README "Wall
//! kinds").
//!
//! Every kind takes an optional `name` (unique), `material` and `porous` (the wall stops
//! particles; DEM walls never enter the fluid solution, so the flag only marks a frit for
//! the outputs). A `spheres` wall is expanded here into fixed particles
//! (`ParticleInit::fixed`), appended after the particles of `[dem.particles]`; a `funnel`
//! into the triangular facets of its plates (two per plate, so that YADE builds the same
//! plates).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::materials::MaterialLookup;
use super::{finite3, v3};
use crate::dem::geometry::walls::facet;
use crate::dem::setup::{BoxFace, ParticleInit, Wall, WallShape};
use crate::error::{check, CaseError};

/// Most spheres one `spheres` wall may expand into.
pub const MAX_WALL_SPHERES: usize = 10_000_000;

/// `[[dem.walls]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WallSection {
    /// Infinite one-sided plane through `point` with `normal` towards the particles.
    Plane {
        point: [f64; 3],
        normal: [f64; 3],
        name: Option<String>,
        material: Option<String>,
        #[serde(default)]
        porous: bool,
    },
    /// Planar convex polygon, vertices in order around its boundary; two-sided unless
    /// `one_sided` (then particles on the side of the right-hand normal of the order).
    Facet {
        vertices: Vec<[f64; 3]>,
        #[serde(default)]
        one_sided: bool,
        name: Option<String>,
        material: Option<String>,
        #[serde(default)]
        porous: bool,
    },
    /// Axis-aligned container holding particles inside; `open` lists absent faces
    /// (`xmin`, `xmax`, `ymin`, `ymax`, `zmin`, `zmax`).
    Box {
        min: [f64; 3],
        max: [f64; 3],
        #[serde(default)]
        open: Vec<BoxFace>,
        name: Option<String>,
        material: Option<String>,
        #[serde(default)]
        porous: bool,
    },
    /// Solid axis-aligned block; particles outside.
    Block {
        min: [f64; 3],
        max: [f64; 3],
        name: Option<String>,
        material: Option<String>,
        #[serde(default)]
        porous: bool,
    },
    /// Cylindrical mantle of `radius` around the axis `start`–`end`, particles inside,
    /// with optional flat caps.
    Cylinder {
        start: [f64; 3],
        end: [f64; 3],
        radius: f64,
        #[serde(default)]
        cap_start: bool,
        #[serde(default)]
        cap_end: bool,
        name: Option<String>,
        material: Option<String>,
        #[serde(default)]
        porous: bool,
    },
    /// Fixed spheres of `radius` at `spacing` (default 2·radius) from `first` along the
    /// segment `along`, and over the parallelogram spanned with `across` when given.
    Spheres {
        radius: f64,
        spacing: Option<f64>,
        first: [f64; 3],
        along: [f64; 3],
        across: Option<[f64; 3]>,
        name: Option<String>,
        material: Option<String>,
        #[serde(default)]
        porous: bool,
    },
    /// A funnel of `plates` inclined plates (SPEC §4.6): a regular polygonal opening of
    /// `throat_diameter` across flats at `center`, each plate rising at `angle_deg` from
    /// the horizontal for `height`; two triangular facets per plate.
    Funnel {
        center: [f64; 3],
        throat_diameter: f64,
        angle_deg: f64,
        height: f64,
        #[serde(default = "default_plates")]
        plates: usize,
        name: Option<String>,
        material: Option<String>,
        #[serde(default)]
        porous: bool,
    },
}

fn default_plates() -> usize {
    8
}

/// Most plates of one `funnel`.
pub const MAX_FUNNEL_PLATES: usize = 1000;

impl WallSection {
    fn common(&self) -> (&Option<String>, &Option<String>, bool) {
        match self {
            WallSection::Plane {
                name,
                material,
                porous,
                ..
            }
            | WallSection::Facet {
                name,
                material,
                porous,
                ..
            }
            | WallSection::Box {
                name,
                material,
                porous,
                ..
            }
            | WallSection::Block {
                name,
                material,
                porous,
                ..
            }
            | WallSection::Cylinder {
                name,
                material,
                porous,
                ..
            }
            | WallSection::Spheres {
                name,
                material,
                porous,
                ..
            }
            | WallSection::Funnel {
                name,
                material,
                porous,
                ..
            } => (name, material, *porous),
        }
    }
}

fn ordered_box(key: &str, min: &[f64; 3], max: &[f64; 3]) -> Result<(), CaseError> {
    finite3(&format!("{key}.min"), min)?;
    finite3(&format!("{key}.max"), max)?;
    if (0..3).any(|a| min[a] >= max[a]) {
        return Err(CaseError::invalid(
            format!("{key}.max"),
            "each component must exceed `min`",
        ));
    }
    Ok(())
}

fn nonzero(key: &str, a: &[f64; 3]) -> Result<Vector3<f64>, CaseError> {
    finite3(key, a)?;
    let v = v3(*a);
    if !(v.norm() > 0.0) {
        return Err(CaseError::invalid(key, "must be a non-zero vector"));
    }
    Ok(v)
}

/// Number of sphere centres at `spacing` on a segment of `length` (both ends included
/// when the length is a multiple of the spacing).
fn count_along(length: f64, spacing: f64) -> usize {
    (length / spacing * (1.0 + 1e-12)).floor() as usize + 1
}

/// Validate the walls and resolve them in file order. The fixed particles of `spheres`
/// walls are returned to be appended after the particles of `[dem.particles]`; until
/// [`place_spheres`] moves them there, a `Spheres { first, .. }` counts from the first
/// wall sphere.
pub fn resolve(
    sections: &[WallSection],
    lookup: &MaterialLookup,
) -> Result<(Vec<Wall>, Vec<ParticleInit>), CaseError> {
    let mut walls = Vec::new();
    let mut spheres: Vec<ParticleInit> = Vec::new();
    for (i, w) in sections.iter().enumerate() {
        let key = format!("dem.walls[{i}]");
        let (name, material, porous) = w.common();
        let material = match material {
            Some(_) => lookup.index(&format!("{key}.material"), material)?,
            None => lookup.index(&format!("{key}.material"), &None).unwrap_or(0),
        };
        if let Some(n) = name {
            if n.is_empty() {
                return Err(CaseError::invalid(
                    format!("{key}.name"),
                    "must not be empty",
                ));
            }
            if let Some(j) = sections[..i]
                .iter()
                .position(|o| o.common().0.as_ref() == Some(n))
            {
                return Err(CaseError::invalid(
                    format!("{key}.name"),
                    format!("wall name `{n}` is already used by dem.walls[{j}]"),
                ));
            }
        }
        if let WallSection::Funnel {
            center,
            throat_diameter,
            angle_deg,
            height,
            plates,
            ..
        } = w
        {
            let f = FunnelGeometry {
                center: *center,
                throat_diameter: *throat_diameter,
                angle_deg: *angle_deg,
                height: *height,
                plates: *plates,
            };
            for (k, vertices) in f.triangles(&key)?.into_iter().enumerate() {
                walls.push(Wall {
                    name: name.as_ref().map(|n| format!("{n}[{k}]")),
                    shape: WallShape::Facet {
                        vertices: vertices.to_vec(),
                        one_sided: false,
                    },
                    material,
                    porous,
                });
            }
            continue;
        }
        let shape = match w {
            WallSection::Funnel { .. } => unreachable!("expanded above"),
            WallSection::Plane { point, normal, .. } => {
                finite3(&format!("{key}.point"), point)?;
                let n = nonzero(&format!("{key}.normal"), normal)?;
                WallShape::Plane {
                    point: v3(*point),
                    normal: n.normalize(),
                }
            }
            WallSection::Facet {
                vertices,
                one_sided,
                ..
            } => {
                for (k, v) in vertices.iter().enumerate() {
                    finite3(&format!("{key}.vertices[{k}]"), v)?;
                }
                let vs: Vec<_> = vertices.iter().map(|v| v3(*v)).collect();
                facet::validate(&vs)
                    .map_err(|e| CaseError::invalid(format!("{key}.vertices"), e))?;
                WallShape::Facet {
                    vertices: vs,
                    one_sided: *one_sided,
                }
            }
            WallSection::Box { min, max, open, .. } => {
                ordered_box(&key, min, max)?;
                let mut faces: Vec<BoxFace> = Vec::new();
                for f in open {
                    if !faces.contains(f) {
                        faces.push(*f);
                    }
                }
                if faces.len() == 6 {
                    return Err(CaseError::invalid(
                        format!("{key}.open"),
                        "every face of the box is open: the wall would have no face",
                    ));
                }
                let (lo, hi) = (v3(*min), v3(*max));
                WallShape::Box {
                    min: lo,
                    max: hi,
                    open: faces,
                }
            }
            WallSection::Block { min, max, .. } => {
                ordered_box(&key, min, max)?;
                WallShape::Block {
                    min: v3(*min),
                    max: v3(*max),
                }
            }
            WallSection::Cylinder {
                start,
                end,
                radius,
                cap_start,
                cap_end,
                ..
            } => {
                finite3(&format!("{key}.start"), start)?;
                finite3(&format!("{key}.end"), end)?;
                check::positive(&format!("{key}.radius"), *radius)?;
                if !((v3(*end) - v3(*start)).norm() > 0.0) {
                    return Err(CaseError::invalid(
                        format!("{key}.end"),
                        "must differ from `start` (the cylinder's axis runs from start to end)",
                    ));
                }
                WallShape::Cylinder {
                    start: v3(*start),
                    end: v3(*end),
                    radius: *radius,
                    cap_start: *cap_start,
                    cap_end: *cap_end,
                }
            }
            WallSection::Spheres {
                radius,
                spacing,
                first,
                along,
                across,
                ..
            } => {
                check::positive(&format!("{key}.radius"), *radius)?;
                let spacing = spacing.unwrap_or(2.0 * radius);
                check::positive(&format!("{key}.spacing"), spacing)?;
                finite3(&format!("{key}.first"), first)?;
                let a = nonzero(&format!("{key}.along"), along)?;
                let na = count_along(a.norm(), spacing);
                let ua = a.normalize();
                let (nb, ub) = match across {
                    None => (1, Vector3::zeros()),
                    Some(b) => {
                        let b = nonzero(&format!("{key}.across"), b)?;
                        if ua.cross(&b.normalize()).norm() < 1e-9 {
                            return Err(CaseError::invalid(
                                format!("{key}.across"),
                                "must not be parallel to `along`",
                            ));
                        }
                        (count_along(b.norm(), spacing), b.normalize())
                    }
                };
                if na.saturating_mul(nb) > MAX_WALL_SPHERES {
                    return Err(CaseError::invalid(
                        format!("{key}.spacing"),
                        format!(
                            "the wall would hold {na} × {nb} spheres; at most \
                             {MAX_WALL_SPHERES} (use a larger spacing or a smaller wall)"
                        ),
                    ));
                }
                let first_index = spheres.len();
                for j in 0..nb {
                    for k in 0..na {
                        spheres.push(ParticleInit {
                            position: v3(*first)
                                + ua * (spacing * k as f64)
                                + ub * (spacing * j as f64),
                            velocity: Vector3::zeros(),
                            radius: *radius,
                            material,
                            fixed: true,
                            tag: 0,
                        });
                    }
                }
                WallShape::Spheres {
                    first: first_index,
                    count: na * nb,
                    radius: *radius,
                }
            }
        };
        walls.push(Wall {
            name: name.clone(),
            shape,
            material,
            porous,
        });
    }
    // The facets of a funnel are named `name[k]`: none may clash with another wall.
    for (k, w) in walls.iter().enumerate() {
        if let Some(n) = &w.name {
            if let Some(j) = walls[..k].iter().position(|o| o.name.as_ref() == Some(n)) {
                return Err(CaseError::invalid(
                    "dem.walls",
                    format!(
                        "walls {j} and {k} are both named `{n}` (a funnel's facets are \
                         named `<name>[k]`)"
                    ),
                ));
            }
        }
    }
    Ok((walls, spheres))
}

/// The plates of a `funnel` wall (SPEC §4.6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FunnelGeometry {
    /// Centre of the throat [m]; the plates rise from its height along +z.
    pub center: [f64; 3],
    /// Throat width across flats (twice the apothem of the opening) [m].
    pub throat_diameter: f64,
    /// Plate inclination from the horizontal, (0, 90] [deg].
    pub angle_deg: f64,
    /// Vertical rise of the plates [m].
    pub height: f64,
    /// Number of plates, 3..=MAX_FUNNEL_PLATES.
    pub plates: usize,
}

impl FunnelGeometry {
    /// Two triangles per plate, plate k facing the axis from the azimuth 2πk/plates
    /// (plate 0 on the +x side): the lower edge at the apothem d/2 at the throat's height,
    /// the upper edge at d/2 + height/tan(angle), `height` above it.
    pub fn triangles(&self, key: &str) -> Result<Vec<[Vector3<f64>; 3]>, CaseError> {
        finite3(&format!("{key}.center"), &self.center)?;
        check::positive(&format!("{key}.throat_diameter"), self.throat_diameter)?;
        check::positive(&format!("{key}.height"), self.height)?;
        if !(self.angle_deg > 0.0 && self.angle_deg <= 90.0) {
            return Err(CaseError::invalid(
                format!("{key}.angle_deg"),
                format!(
                    "{} is outside (0, 90]: the plates' inclination from the horizontal \
                     in degrees (90: a vertical prism)",
                    self.angle_deg
                ),
            ));
        }
        if !(3..=MAX_FUNNEL_PLATES).contains(&self.plates) {
            return Err(CaseError::invalid(
                format!("{key}.plates"),
                format!("{} is outside 3..={MAX_FUNNEL_PLATES}", self.plates),
            ));
        }
        let n = self.plates as f64;
        let half = std::f64::consts::PI / n;
        let a0 = 0.5 * self.throat_diameter;
        // tan(90°) is 1.6e16 in floating point: the run is 0 to rounding.
        let a1 = a0 + self.height / self.angle_deg.to_radians().tan();
        let c = v3(self.center);
        let corner = |apothem: f64, azimuth: f64, z: f64| {
            let r = apothem / half.cos();
            c + Vector3::new(r * azimuth.cos(), r * azimuth.sin(), z)
        };
        let mut out = Vec::with_capacity(2 * self.plates);
        for k in 0..self.plates {
            let phi = 2.0 * half * k as f64;
            let l0 = corner(a0, phi - half, 0.0);
            let l1 = corner(a0, phi + half, 0.0);
            let u0 = corner(a1, phi - half, self.height);
            let u1 = corner(a1, phi + half, self.height);
            out.push([l0, l1, u1]);
            out.push([l0, u1, u0]);
        }
        Ok(out)
    }
}

/// Number the fixed spheres of `spheres` walls after the `n_particles` particles of
/// `[dem.particles]`, where they are appended.
pub fn place_spheres(walls: &mut [Wall], n_particles: usize) {
    for w in walls.iter_mut() {
        if let WallShape::Spheres { first, .. } = &mut w.shape {
            *first += n_particles;
        }
    }
}

/// Refuse a closed `box` (no open face) holding none of `particles`: none can ever enter
/// it, and what the user meant is almost surely a solid block (what `box` meant in earlier
/// versions).
pub fn check_closed_boxes(walls: &[Wall], particles: &[ParticleInit]) -> Result<(), CaseError> {
    for (i, w) in walls.iter().enumerate() {
        if let WallShape::Box { min, max, open } = &w.shape {
            let inside = |x: &Vector3<f64>| (0..3).all(|a| x[a] > min[a] && x[a] < max[a]);
            if open.is_empty() && !particles.iter().any(|p| inside(&p.position)) {
                return Err(CaseError::invalid(
                    format!("dem.walls[{i}].kind"),
                    "a `box` is a closed container and this one holds no particle, so \
                     none can ever enter it; for a solid block with the particles \
                     outside (what `box` meant in earlier versions) write kind = \
                     \"block\"",
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::setup::Material;

    fn materials() -> Vec<Material> {
        vec![Material {
            name: "glass".into(),
            density: 2500.0,
            young: 0.0,
            poisson: 0.0,
            kn: 0.0,
            ks: 0.0,
        }]
    }

    fn particle(z: f64) -> ParticleInit {
        ParticleInit {
            position: Vector3::new(0.5, 0.5, z),
            velocity: Vector3::zeros(),
            radius: 0.05,
            material: 0,
            fixed: false,
            tag: 0,
        }
    }

    fn walls(toml_text: &str) -> Vec<WallSection> {
        #[derive(Deserialize)]
        struct W {
            walls: Vec<WallSection>,
        }
        toml::from_str::<W>(toml_text).unwrap().walls
    }

    fn run(
        toml_text: &str,
        particles: &[ParticleInit],
    ) -> Result<(Vec<Wall>, Vec<ParticleInit>), CaseError> {
        let m = materials();
        let lookup = MaterialLookup {
            materials: &m,
            default: None,
        };
        let (mut w, spheres) = resolve(&walls(toml_text), &lookup)?;
        check_closed_boxes(&w, particles)?;
        place_spheres(&mut w, particles.len());
        Ok((w, spheres))
    }

    #[test]
    fn spheres_wall_expands_into_fixed_particles_after_the_others() {
        let (w, s) = run(
            r#"
            [[walls]]
            kind = "spheres"
            name = "rough left"
            radius = 0.0005
            first = [0.0, 0.0, 0.0005]
            along = [0.0, 0.0, 0.01]
            porous = true
            [[walls]]
            kind = "spheres"
            radius = 0.001
            spacing = 0.003
            first = [0.0, 0.0, 0.0]
            along = [0.01, 0.0, 0.0]
            across = [0.0, 0.006, 0.0]
            "#,
            &[particle(0.5), particle(0.7)],
        )
        .unwrap();
        // 0.01 / 0.001 + 1 = 11 along the segment, then 4 × 3 over the parallelogram
        assert_eq!(s.len(), 11 + 12);
        assert!(s.iter().all(|p| p.fixed && p.velocity == Vector3::zeros()));
        assert_eq!(
            w[0].shape,
            WallShape::Spheres {
                first: 2,
                count: 11,
                radius: 0.0005
            }
        );
        assert_eq!(
            w[1].shape,
            WallShape::Spheres {
                first: 13,
                count: 12,
                radius: 0.001
            }
        );
        assert!((s[10].position.z - 0.0105).abs() < 1e-15);
        assert!((s[11 + 11].position - Vector3::new(0.009, 0.006, 0.0)).norm() < 1e-15);
        assert_eq!(w[0].name.as_deref(), Some("rough left"));
        assert!(w[0].porous && !w[1].porous);
    }

    #[test]
    fn a_closed_box_holding_no_particle_points_at_block() {
        let box_toml = r#"
            [[walls]]
            kind = "box"
            min = [0.0, 0.0, 0.0]
            max = [1.0, 1.0, 1.0]
            "#;
        let e = run(box_toml, &[particle(1.5)]).unwrap_err();
        assert_eq!(e.key, "dem.walls[0].kind");
        assert!(e.message.contains("kind = \"block\""), "{}", e.message);
        // a container with a particle inside, or an open one, is fine
        let (w, _) = run(box_toml, &[particle(0.5)]).unwrap();
        assert!(matches!(&w[0].shape, WallShape::Box { open, .. } if open.is_empty()));
        let open_toml = format!("{box_toml}open = [\"zmax\", \"zmax\"]\n");
        let (w, _) = run(&open_toml, &[particle(1.5)]).unwrap();
        assert!(matches!(&w[0].shape, WallShape::Box { open, .. } if open == &vec![BoxFace::Zmax]));
        let all = format!(
            "{box_toml}open = [\"xmin\", \"xmax\", \"ymin\", \"ymax\", \"zmin\", \"zmax\"]\n"
        );
        assert_eq!(
            run(&all, &[particle(0.5)]).unwrap_err().key,
            "dem.walls[0].open"
        );
    }

    #[test]
    fn a_funnel_is_two_triangles_per_plate_at_its_angle_around_its_throat() {
        for (angle, plates) in [(30.0, 8), (45.0, 8), (70.0, 8), (90.0, 3), (60.0, 12)] {
            let (w, _) = run(
                &format!(
                    r#"
            [[walls]]
            kind = "funnel"
            name = "f"
            center = [1.0, 2.0, 3.0]
            throat_diameter = 1.0
            angle_deg = {angle}
            height = 1.5
            plates = {plates}
            "#
                ),
                &[particle(0.5)],
            )
            .unwrap();
            assert_eq!(w.len(), 2 * plates);
            assert_eq!(w[1].name.as_deref(), Some("f[1]"));
            let c = Vector3::new(1.0, 2.0, 3.0);
            for (k, wall) in w.iter().enumerate() {
                let WallShape::Facet { vertices: v, .. } = &wall.shape else {
                    panic!("{k}: {:?}", wall.shape)
                };
                let n = (v[1] - v[0]).cross(&(v[2] - v[0])).normalize();
                // The plate's inclination from the horizontal.
                let tilt = n.z.abs().acos().to_degrees();
                assert!((tilt - angle).abs() < 1e-9, "{k}: {tilt} vs {angle}");
                // The lower edge (both ends at the throat's height) at the apothem 0.5 m.
                let low: Vec<_> = v.iter().filter(|p| (p.z - 3.0).abs() < 1e-12).collect();
                assert!(!low.is_empty());
                let plate = &w[2 * (k / 2)].shape;
                let WallShape::Facet { vertices: p, .. } = plate else {
                    unreachable!()
                };
                let mid = 0.5 * (p[0] + p[1]) - c;
                assert!((mid.norm() - 0.5).abs() < 1e-12, "{k}: {}", mid.norm());
                // Every vertex within the height of the plates.
                assert!(v.iter().all(|p| p.z >= 3.0 - 1e-12 && p.z <= 4.5 + 1e-12));
            }
        }
        let bad = |extra: &str| {
            run(
                &format!("[[walls]]\nkind = \"funnel\"\ncenter = [0.0, 0.0, 0.0]\n{extra}\n"),
                &[particle(0.5)],
            )
            .unwrap_err()
            .key
        };
        let ok = "throat_diameter = 1.0\nheight = 1.0\n";
        assert_eq!(
            bad(&format!("{ok}angle_deg = 0.0")),
            "dem.walls[0].angle_deg"
        );
        assert_eq!(
            bad(&format!("{ok}angle_deg = 95.0")),
            "dem.walls[0].angle_deg"
        );
        assert_eq!(
            bad(&format!("{ok}angle_deg = 45.0\nplates = 2")),
            "dem.walls[0].plates"
        );
        assert_eq!(
            bad("throat_diameter = -1.0\nheight = 1.0\nangle_deg = 45.0"),
            "dem.walls[0].throat_diameter"
        );
        // A facet named like one of the funnel's facets.
        let e = run(
            r#"
            [[walls]]
            kind = "funnel"
            name = "f"
            center = [0.0, 0.0, 0.0]
            throat_diameter = 1.0
            angle_deg = 45.0
            height = 1.0
            [[walls]]
            kind = "facet"
            name = "f[3]"
            vertices = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
            "#,
            &[particle(0.5)],
        )
        .unwrap_err();
        assert_eq!(e.key, "dem.walls");
        assert!(e.message.contains("`f[3]`"), "{}", e.message);
    }

    #[test]
    fn bad_walls_name_their_key() {
        let p = [particle(0.5)];
        let key = |t: &str| run(t, &p).unwrap_err().key;
        assert_eq!(
            key(r#"
            [[walls]]
            kind = "facet"
            vertices = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.1], [0.0, 1.0, 0.0]]
            "#),
            "dem.walls[0].vertices"
        );
        assert_eq!(
            key(r#"
            [[walls]]
            kind = "cylinder"
            start = [0.0, 0.0, 0.0]
            end = [0.0, 0.0, 0.0]
            radius = 1.0
            "#),
            "dem.walls[0].end"
        );
        assert_eq!(
            key(r#"
            [[walls]]
            kind = "cylinder"
            start = [0.0, 0.0, 0.0]
            end = [0.0, 0.0, 1.0]
            radius = -1.0
            "#),
            "dem.walls[0].radius"
        );
        assert_eq!(
            key(r#"
            [[walls]]
            kind = "spheres"
            radius = 0.001
            first = [0.0, 0.0, 0.0]
            along = [0.0, 0.0, 0.01]
            across = [0.0, 0.0, -0.02]
            "#),
            "dem.walls[0].across"
        );
        assert_eq!(
            key(r#"
            [[walls]]
            kind = "block"
            min = [0.0, 0.0, 0.0]
            max = [1.0, 0.0, 1.0]
            "#),
            "dem.walls[0].max"
        );
    }
}
