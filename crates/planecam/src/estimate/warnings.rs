//! The warnings of a single-view estimate about what the view does not determine: f (nearly
//! fronto-parallel views), alpha (near eq. 11's degenerate set) and a distortion that folds
//! over inside the image.

use super::options::{AlphaModel, EstimateOptions, ALPHA_UNDETERMINED_STD};
use super::result::Mat15;
use crate::camera::Camera;
use crate::refine::Modes;

/// Appends the warnings about f, alpha and the distortion's fold at the solution `camera` with
/// covariance `cov` (`modes`: those of the fit).
pub(crate) fn determination(
    camera: &Camera,
    cov: &Mat15,
    modes: &Modes,
    opts: &EstimateOptions,
    warnings: &mut Vec<String>,
) {
    let std_f = cov[(0, 0)].sqrt();
    if std_f > camera.intrinsics.f {
        warnings.push(format!(
            "this view does not determine f: its std ({std_f:.0} px) exceeds f itself ({:.0} px); the plane is seen nearly head-on (fronto-parallel) or with too little perspective: tilt the target, or give f",
            camera.intrinsics.f
        ));
    }
    let std_alpha = cov[(1, 1)].sqrt();
    if opts.alpha == AlphaModel::Free
        && std_alpha > ALPHA_UNDETERMINED_STD * camera.intrinsics.alpha
    {
        warnings.push(format!(
            "this view does not determine alpha (fy / fx): its std ({std_alpha:.3}) exceeds {:.0} % of alpha ({:.3}); too few points, too little perspective, or a plane nearly parallel to the camera's x or y axis (paper eq. 11, as in broadcast views with no roll): pass alpha=\"prior\" (square pixels) or the known alpha",
            100.0 * ALPHA_UNDETERMINED_STD,
            camera.intrinsics.alpha
        ));
    }
    if let Some((w, h)) = opts.image_size {
        if modes.is_estimated(4) {
            if let Some(r) = camera.fold_radius_in_image(w, h) {
                warnings.push(format!(
                    "the estimated distortion folds over {r:.0} px from the principal point, inside the image: it is not valid beyond the points"
                ));
            }
        }
    }
}
