//! What a view sees besides its plane points: lines (on the plane or off it), circles and arcs
//! on the plane, and points off the plane ([`ViewElements`]). Plain data, a leaf of the engine;
//! their residuals are in `curves.rs` and `scalar.rs`.

use nalgebra::{Vector2, Vector3};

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

/// One view's elements other than its plane points. Each curve pixel gives one residual (its
/// signed distance to the projected curve), each point off the plane two.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ViewElements {
    pub lines: Vec<Line>,
    pub circles: Vec<Circle>,
    /// Points off the plane (world frame: z along x cross y of the plane's axes).
    pub off_plane: Vec<Vector3<f64>>,
    /// One pixel per point of `off_plane`.
    pub off_plane_image: Vec<Vector2<f64>>,
}

impl ViewElements {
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
