//! The points in use and the outliers of a calibration: the views' residuals at a solution,
//! and the views and corners flagged by robust thresholds (median and MAD of the views'
//! median residuals; the Rayleigh median of the corners' residuals).

use nalgebra::Vector2;

use super::options::CalibrateOptions;
use super::views::PlaneView;
use crate::camera::Camera;
use crate::refine::{Pose, ViewData};

/// The points of the views in use: per used view, (its index, the kept point indices, the
/// kept object points and pixels).
pub(crate) struct Active {
    /// The views in use.
    pub views: Vec<ActiveView>,
}

/// A view in use: its index, the kept point indices, their object points and pixels.
pub(crate) type ActiveView = (usize, Vec<usize>, Vec<Vector2<f64>>, Vec<Vector2<f64>>);

impl Active {
    /// The views' data for the refinement.
    pub(crate) fn data(&self) -> Vec<ViewData<'_>> {
        self.views
            .iter()
            .map(|(_, _, o, q)| ViewData {
                object: o,
                image: q,
            })
            .collect()
    }

    /// The number of points in use.
    pub(crate) fn points(&self) -> usize {
        self.views.iter().map(|v| v.2.len()).sum()
    }
}

/// Observed minus projected pixels of one view (NaN behind the camera).
pub(crate) fn residuals_of(camera: &Camera, pose: &Pose, v: &PlaneView) -> Vec<Vector2<f64>> {
    let (r1, r2) = (pose.rotation.column(0), pose.rotation.column(1));
    v.object
        .iter()
        .zip(&v.image)
        .map(|(p, q)| {
            let xc = r1 * p.x + r2 * p.y + pose.translation;
            camera
                .project(&xc)
                .map_or(Vector2::repeat(f64::NAN), |uv| q - uv)
        })
        .collect()
}

/// The median (sorts `v`); NaN for no values.
fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Views and corners far from the others (robust thresholds, see [`CalibrateOptions`]).
pub(crate) fn flag(
    residuals: &[Vec<Vector2<f64>>],
    used: &[usize],
    opts: &CalibrateOptions,
) -> (Vec<usize>, Vec<(usize, usize)>) {
    // Views: by their median residual, which one bad corner does not move, against the
    // median and MAD of those medians over the views.
    let typical: Vec<f64> = used
        .iter()
        .map(|&i| median(&mut residuals[i].iter().map(|e| e.norm()).collect::<Vec<_>>()))
        .collect();
    let med = median(&mut typical.clone());
    let mut dev: Vec<f64> = typical.iter().map(|r| (r - med).abs()).collect();
    let mad = 1.4826 * median(&mut dev);
    // Residuals under a thousandth of a pixel are rounding, never outliers (noise-free data).
    const FLOOR_PX: f64 = 1e-3;
    let view_limit = (opts.view_threshold * med)
        .max(med + 5.0 * mad)
        .max(FLOOR_PX);
    let views: Vec<usize> = if used.len() >= 3 {
        used.iter()
            .zip(&typical)
            .filter(|(_, &m)| m > view_limit)
            .map(|(&i, _)| i)
            .collect()
    } else {
        Vec::new()
    };
    // Corners: of the other views, against the residual distribution of those views.
    let rest: Vec<usize> = used
        .iter()
        .copied()
        .filter(|i| !views.contains(i))
        .collect();
    let mut norms: Vec<f64> = rest
        .iter()
        .flat_map(|&i| residuals[i].iter().map(|e| e.norm()))
        .filter(|e| e.is_finite())
        .collect();
    // Rayleigh: the median of |e| is sigma sqrt(2 ln 2) for Gaussian noise of sigma per axis.
    let sigma = median(&mut norms) / (2.0 * std::f64::consts::LN_2).sqrt();
    let limit = (opts.outlier_threshold * sigma).max(FLOOR_PX);
    let points = rest
        .iter()
        .flat_map(|&i| {
            residuals[i]
                .iter()
                .enumerate()
                .filter(move |(_, e)| e.norm() > limit)
                .map(move |(j, _)| (i, j))
        })
        .collect();
    (views, points)
}

/// Every view's residuals at `camera` and `poses` (NaN for views without a pose).
pub(crate) fn all_residuals(
    camera: &Camera,
    poses: &[Option<Pose>],
    plane_views: &[PlaneView],
) -> Vec<Vec<Vector2<f64>>> {
    (0..plane_views.len())
        .map(|i| match &poses[i] {
            Some(p) => residuals_of(camera, p, &plane_views[i]),
            None => vec![Vector2::repeat(f64::NAN); plane_views[i].object.len()],
        })
        .collect()
}
