//! Walls: the exact sphere–wall narrow phase of every wall kind, one file per kind
//! ([`plane`], [`facet`], [`container`] for `box`, [`block`], [`cylinder`]; a `spheres`
//! wall is made of fixed particles and has no geometry of its own), and [`WallSet`], the
//! scene's walls prepared for contact detection.
//!
//! A wall is made of *parts*, each making at most one contact with a sphere: a plane,
//! facet or block is one part, a container one part per closed face, a cylinder its
//! mantle and closed caps. Parts are numbered through the whole scene (wall 0's parts
//! first); a particle–wall contact is keyed by (particle, part). Every kind returns the
//! normal from the sphere into the wall, the overlap δ and the arm: the contact point
//! lies on the wall surface, at `x + normal · arm_a`.
//!
//! To add a wall kind: a [`WallShape`] variant, a file here with its `distance`,
//! `contact` (and `bounds` when finite), its arm in [`WallGeometry`], the case schema in
//! `case::dem::walls`, and its YADE mapping (or refusal) in `backends::yade`.

pub mod block;
pub mod container;
pub mod cylinder;
pub mod facet;
pub mod plane;

use nalgebra::Vector3;

use super::narrow_phase::ContactGeometry;
use crate::dem::setup::{Wall, WallShape};

/// Axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: Vector3<f64>,
    pub max: Vector3<f64>,
}

impl Aabb {
    /// Smallest box holding `points` (not empty).
    pub fn of_points(points: &[Vector3<f64>]) -> Self {
        let mut b = Aabb {
            min: points[0],
            max: points[0],
        };
        for p in points {
            b.min = b.min.inf(p);
            b.max = b.max.sup(p);
        }
        b
    }
}

/// One wall prepared for contact detection.
#[derive(Debug, Clone, PartialEq)]
pub enum WallGeometry {
    Plane(plane::Plane),
    Facet(facet::Facet),
    Container(container::Container),
    Block(block::Block),
    Cylinder(cylinder::Cylinder),
    /// A wall of fixed spheres: its spheres are particles.
    Spheres,
}

impl WallGeometry {
    /// Prepare a resolved wall shape.
    pub fn new(shape: &WallShape) -> Self {
        match shape {
            WallShape::Plane { point, normal } => WallGeometry::Plane(plane::Plane {
                point: *point,
                normal: *normal,
            }),
            WallShape::Facet {
                vertices,
                one_sided,
            } => WallGeometry::Facet(facet::Facet::new(vertices, *one_sided)),
            WallShape::Box { min, max, open } => {
                WallGeometry::Container(container::Container::new(*min, *max, open))
            }
            WallShape::Block { min, max } => WallGeometry::Block(block::Block {
                min: *min,
                max: *max,
            }),
            WallShape::Cylinder {
                start,
                end,
                radius,
                cap_start,
                cap_end,
            } => WallGeometry::Cylinder(cylinder::Cylinder::new(
                *start, *end, *radius, *cap_start, *cap_end,
            )),
            WallShape::Spheres { .. } => WallGeometry::Spheres,
        }
    }

    /// Number of parts.
    pub fn parts(&self) -> usize {
        match self {
            WallGeometry::Plane(_) | WallGeometry::Facet(_) | WallGeometry::Block(_) => 1,
            WallGeometry::Container(c) => c.parts(),
            WallGeometry::Cylinder(c) => c.parts(),
            WallGeometry::Spheres => 0,
        }
    }

    /// Bounds of part `part`; `None` for an unbounded part (a plane).
    pub fn bounds(&self, part: usize) -> Option<Aabb> {
        match self {
            WallGeometry::Plane(_) | WallGeometry::Spheres => None,
            WallGeometry::Facet(f) => Some(f.bounds()),
            WallGeometry::Container(c) => Some(c.bounds(part)),
            WallGeometry::Block(b) => Some(b.bounds()),
            WallGeometry::Cylinder(c) => Some(c.bounds(part)),
        }
    }

    /// Distance from `x` to part `part` (signed for a plane and a block: negative behind
    /// or inside) [m]. A sphere of radius r can touch the part only if this is below r.
    #[inline]
    pub fn distance(&self, part: usize, x: &Vector3<f64>) -> f64 {
        match self {
            WallGeometry::Plane(p) => p.distance(x),
            WallGeometry::Facet(f) => f.distance(x),
            WallGeometry::Container(c) => c.distance(part, x),
            WallGeometry::Block(b) => b.distance(x),
            WallGeometry::Cylinder(c) => c.distance(part, x),
            WallGeometry::Spheres => f64::INFINITY,
        }
    }

    /// Contact of a sphere (centre `x`, radius `r`) with part `part`.
    #[inline]
    pub fn contact(&self, part: usize, x: &Vector3<f64>, r: f64) -> Option<ContactGeometry> {
        match self {
            WallGeometry::Plane(p) => p.contact(x, r),
            WallGeometry::Facet(f) => f.contact(x, r),
            WallGeometry::Container(c) => c.contact(part, x, r),
            WallGeometry::Block(b) => b.contact(x, r),
            WallGeometry::Cylinder(c) => c.contact(part, x, r),
            WallGeometry::Spheres => None,
        }
    }
}

/// The walls of a scene, prepared, with their parts numbered through the scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WallSet {
    walls: Vec<WallGeometry>,
    /// (wall, part within the wall) of every scene part.
    parts: Vec<(u32, u32)>,
    /// First scene part of each wall.
    first: Vec<u32>,
}

impl WallSet {
    pub fn new(walls: &[Wall]) -> Self {
        let mut set = WallSet::default();
        for (w, wall) in walls.iter().enumerate() {
            let g = WallGeometry::new(&wall.shape);
            set.first.push(set.parts.len() as u32);
            for p in 0..g.parts() {
                set.parts.push((w as u32, p as u32));
            }
            set.walls.push(g);
        }
        set
    }

    /// Number of walls.
    pub fn walls(&self) -> usize {
        self.walls.len()
    }

    /// Number of parts in the scene.
    pub fn parts(&self) -> usize {
        self.parts.len()
    }

    /// Wall of scene part `part`.
    #[inline]
    pub fn wall_of(&self, part: usize) -> usize {
        self.parts[part].0 as usize
    }

    /// Scene parts of wall `wall`.
    pub fn parts_of(&self, wall: usize) -> std::ops::Range<usize> {
        let start = self.first[wall] as usize;
        start..start + self.walls[wall].parts()
    }

    /// Bounds of scene part `part` (`None`: unbounded).
    pub fn bounds(&self, part: usize) -> Option<Aabb> {
        let (w, p) = self.parts[part];
        self.walls[w as usize].bounds(p as usize)
    }

    /// Distance from `x` to scene part `part` ([`WallGeometry::distance`]).
    #[inline]
    pub fn distance(&self, part: usize, x: &Vector3<f64>) -> f64 {
        let (w, p) = self.parts[part];
        self.walls[w as usize].distance(p as usize, x)
    }

    /// Contact of a sphere with scene part `part`.
    #[inline]
    pub fn contact(&self, part: usize, x: &Vector3<f64>, r: f64) -> Option<ContactGeometry> {
        let (w, p) = self.parts[part];
        self.walls[w as usize].contact(p as usize, x, r)
    }
}
