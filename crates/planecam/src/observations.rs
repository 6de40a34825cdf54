//! What was observed: the one input type of every estimator (the single-view solvers, the
//! robust estimator, the batch and the multi-view calibration).
//!
//! An observation is a set of known object features with their images. Today the features are
//! points: [`ObjectPoints::Plane`] (2-D coordinates on the world plane z = 0) or
//! [`ObjectPoints::Space`] (coplanar 3-D points in any frame), each paired with one pixel per
//! point (`image: &[Vector2<f64>]`, passed beside them or together in a [`View`]). A new kind
//! of observation (lines, circles) becomes a new variant here (with its image counterpart in
//! [`View`]), and every entry point gains it without a new function.

use nalgebra::{Vector2, Vector3};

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
}

impl ObjectPoints<'_> {
    /// The number of points.
    pub fn len(&self) -> usize {
        match self {
            ObjectPoints::Plane(p) => p.len(),
            ObjectPoints::Space(p) => p.len(),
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
