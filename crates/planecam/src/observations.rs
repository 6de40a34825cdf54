//! What was observed: the one input type of every estimator (the single-view solvers, the
//! robust estimator, the batch and the multi-view calibration).
//!
//! An observation is a set of known object features with their images: points,
//! [`ObjectPoints::Plane`] (2-D coordinates on the world plane z = 0) or
//! [`ObjectPoints::Space`] (coplanar 3-D points in any frame), each paired with one pixel per
//! point (`image: &[Vector2<f64>]`, passed beside them or together in a [`View`]); and
//! [`ObjectPoints::Field`]: plane points (possibly none) with [`Elements`] beside them, the
//! lines ([`Line`], on the plane or off it), circles and arcs ([`Circle`]) and points off the
//! plane of a sports field, each with its own pixels.

use nalgebra::{Vector2, Vector3};

use crate::error::{Arg, Error};

/// The error of an entry point that does not take lines, circles or points off the plane
/// ([`ObjectPoints::Field`] with elements); `what` names it.
pub(crate) fn elements_not_taken(what: &str) -> Error {
    Error::InvalidValue {
        arg: Arg::Lines,
        problem: format!(
            "(and circles, off_plane) are not taken by {what}: pass them to estimate, or give points only"
        ),
    }
}

/// The object points of one view: plane coordinates, or coplanar 3-D points in any frame.
///
/// Slices, `Vec`s and arrays of `Vector2` / `Vector3` convert into it (`From`), so an entry
/// point taking `impl Into<ObjectPoints>` accepts `&points` directly.
#[derive(Debug, Clone, Copy)]
pub enum ObjectPoints<'a> {
    /// Plane coordinates (x, y) on the world plane z = 0, one unit on both axes.
    Plane(&'a [Vector2<f64>]),
    /// Coplanar 3-D points in any frame (their plane is fitted).
    Space(&'a [Vector3<f64>]),
    /// Plane coordinates (as [`ObjectPoints::Plane`], possibly none) and lines, circles and
    /// points off the plane beside them, in the plane's frame (z along x cross y).
    Field {
        points: &'a [Vector2<f64>],
        elements: &'a Elements,
    },
}

impl ObjectPoints<'_> {
    /// The number of points (of a [`ObjectPoints::Field`], its plane points).
    pub fn len(&self) -> usize {
        match self {
            ObjectPoints::Plane(p) => p.len(),
            ObjectPoints::Space(p) => p.len(),
            ObjectPoints::Field { points, .. } => points.len(),
        }
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl<'a> From<&'a [Vector2<f64>]> for ObjectPoints<'a> {
    fn from(p: &'a [Vector2<f64>]) -> Self {
        ObjectPoints::Plane(p)
    }
}

impl<'a> From<&'a Vec<Vector2<f64>>> for ObjectPoints<'a> {
    fn from(p: &'a Vec<Vector2<f64>>) -> Self {
        ObjectPoints::Plane(p)
    }
}

impl<'a, const N: usize> From<&'a [Vector2<f64>; N]> for ObjectPoints<'a> {
    fn from(p: &'a [Vector2<f64>; N]) -> Self {
        ObjectPoints::Plane(p)
    }
}

impl<'a> From<&'a [Vector3<f64>]> for ObjectPoints<'a> {
    fn from(p: &'a [Vector3<f64>]) -> Self {
        ObjectPoints::Space(p)
    }
}

impl<'a> From<&'a Vec<Vector3<f64>>> for ObjectPoints<'a> {
    fn from(p: &'a Vec<Vector3<f64>>) -> Self {
        ObjectPoints::Space(p)
    }
}

impl<'a, const N: usize> From<&'a [Vector3<f64>; N]> for ObjectPoints<'a> {
    fn from(p: &'a [Vector3<f64>; N]) -> Self {
        ObjectPoints::Space(p)
    }
}

/// One view as given: its object points and their pixels, in the same order.
#[derive(Debug, Clone, Copy)]
pub struct View<'a> {
    /// The known object points.
    pub object: ObjectPoints<'a>,
    /// One pixel per object point.
    pub image: &'a [Vector2<f64>],
}

/// A 3-D line through `a` and `b` (distinct; in the world frame, the plane z = 0), seen at
/// `pixels` anywhere along its image.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    pub a: Vector3<f64>,
    pub b: Vector3<f64>,
    pub pixels: Vec<Vector2<f64>>,
}

/// A circle on the plane z = 0 (centre, radius > 0), seen at `pixels` along its image (an arc
/// is a circle with pixels on part of it).
#[derive(Debug, Clone, PartialEq)]
pub struct Circle {
    pub centre: Vector2<f64>,
    pub radius: f64,
    pub pixels: Vec<Vector2<f64>>,
}

/// One view's elements other than its plane points: the lines, circles and points off the
/// plane of a sports field (their pixels with them). Each curve pixel gives one residual (its
/// signed distance to the projected curve), each point off the plane two.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Elements {
    pub lines: Vec<Line>,
    pub circles: Vec<Circle>,
    /// Points off the plane (world frame: z along x cross y of the plane's axes).
    pub off_plane: Vec<Vector3<f64>>,
    /// One pixel per point of `off_plane`.
    pub off_plane_image: Vec<Vector2<f64>>,
}

impl Elements {
    /// The number of residuals: one per curve pixel, two per point off the plane.
    pub fn residuals(&self) -> usize {
        self.lines.iter().map(|l| l.pixels.len()).sum::<usize>()
            + self.circles.iter().map(|c| c.pixels.len()).sum::<usize>()
            + 2 * self.off_plane.len()
    }

    /// Whether there is nothing besides the plane points.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty() && self.circles.is_empty() && self.off_plane.is_empty()
    }
}
