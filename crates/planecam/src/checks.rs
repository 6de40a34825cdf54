//! The input checks every solver runs first (counts, finite coordinates, their supported
//! range and extent, the principal point), and the number format of the error messages.
//! A leaf: it depends on the error type and the camera's principal-point check only.

use nalgebra::{SVector, Vector2};

use crate::camera;
use crate::error::{Arg, Error, Result};

/// A number for a message: plain for moderate magnitudes, in exponent notation otherwise (not
/// the 300 digits of `{}` for 1e300).
pub(crate) fn fmt_num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The largest absolute value of a coordinate (object points, pixels, principal point) that
/// the solvers accept. Beyond it the products of the homography's entries in eq. (10)
/// overflow or underflow and the answer would be a wrong error or a wrong number.
pub const MAX_COORDINATE: f64 = 1e30;

/// The smallest extent (largest coordinate range over the axes) of a set of object points that
/// the solvers accept, in object units; points that coincide exactly (extent 0) are reported
/// as repeated points instead.
pub const MIN_SPAN: f64 = 1e-100;

/// Refuses non-finite coordinates and coordinates beyond [`MAX_COORDINATE`] (O(N)).
fn check_finite<const D: usize>(arg: Arg, points: &[SVector<f64, D>]) -> Result<()> {
    // Branch-free scan first (`&`, not `&&`; NaN fails the comparison); the search for the
    // culprit only on failure.
    let all_ok = points.iter().fold(true, |ok, p| {
        p.iter().fold(ok, |ok, v| ok & (v.abs() <= MAX_COORDINATE))
    });
    if all_ok {
        return Ok(());
    }
    for (index, p) in points.iter().enumerate() {
        if let Some(v) = p.iter().find(|v| !v.is_finite()) {
            let what = if v.is_nan() { "NaN" } else { "infinite" };
            return Err(Error::NonFinite { arg, index, what });
        }
        if let Some(v) = p.iter().find(|v| !(v.abs() <= MAX_COORDINATE)) {
            return Err(Error::OutOfRange {
                arg,
                problem: format!(
                    "has the coordinate {v:e} (point {index}), beyond the supported range \
                     [-{MAX_COORDINATE:e}, {MAX_COORDINATE:e}]: express the points in a \
                     smaller unit or relative to a nearby origin"
                ),
            });
        }
    }
    Ok(())
}

/// Refuses object points whose extent is positive but below [`MIN_SPAN`] (O(N)).
fn check_span<const D: usize>(arg: Arg, points: &[SVector<f64, D>]) -> Result<()> {
    let Some(first) = points.first() else {
        return Ok(());
    };
    let (lo, hi) = points
        .iter()
        .fold((*first, *first), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
    let span = (hi - lo).max();
    if span > 0.0 && span < MIN_SPAN {
        return Err(Error::OutOfRange {
            arg,
            problem: format!(
                "span only {span:e} units, below the supported {MIN_SPAN:e}: express the points \
                 in a larger unit"
            ),
        });
    }
    Ok(())
}

/// One image point per object point, at least four, finite and within [`MAX_COORDINATE`],
/// the object points spanning at least [`MIN_SPAN`].
pub(crate) fn check_counts<const D: usize>(
    object: &[SVector<f64, D>],
    image: &[Vector2<f64>],
) -> Result<()> {
    if object.len() != image.len() {
        return Err(Error::LengthMismatch {
            object: object.len(),
            image: image.len(),
        });
    }
    if object.len() < 4 {
        return Err(Error::TooFewPoints {
            arg: Arg::ObjectPoints,
            got: object.len(),
        });
    }
    check_finite(Arg::ObjectPoints, object)?;
    check_finite(Arg::ImagePoints, image)?;
    check_span(Arg::ObjectPoints, object)
}

/// The checks of [`check_counts`], and a finite principal point within [`MAX_COORDINATE`]
/// (the solvers then check their options).
pub(crate) fn check_inputs<const D: usize>(
    object: &[SVector<f64, D>],
    image: &[Vector2<f64>],
    pp: &Vector2<f64>,
) -> Result<()> {
    check_counts(object, image)?;
    camera::check_principal_point(pp)?;
    if !(pp.abs().max() <= MAX_COORDINATE) {
        return Err(Error::OutOfRange {
            arg: Arg::PrincipalPoint,
            problem: format!(
                "({:e}, {:e}) is beyond the supported range [-{MAX_COORDINATE:e}, {MAX_COORDINATE:e}]",
                pp.x, pp.y
            ),
        });
    }
    Ok(())
}
