//! Binding of the paper's solver (`planecam::solve_p4p`) and of the homography
//! (`planecam::find_homography`): conversion only.

use numpy::{PyArray1, PyArray2};
use planecam::interrupt::Never;
use planecam::{Arg, Error};
use pyo3::prelude::*;

use crate::convert::{
    fmt_vec, g, mat3, read_image_points, read_object_points, ObjectArray, DETACH_MIN_POINTS,
};
use crate::errors::to_py_err;
use crate::options::{guard, solve_options, Given};
use crate::result::{self, HasCamera};

/// The result of `solve_p4p`: intrinsics, pose (world to camera, X_cam = R X + t), the
/// homography used and the fit quality. Immutable; array attributes are fresh copies.
#[pyclass(frozen, name = "Solution", module = "planecam")]
struct PySolution {
    inner: planecam::Solution,
}

impl result::HasCamera for PySolution {
    fn camera(&self) -> result::CameraView<'_> {
        let s = &self.inner;
        result::CameraView {
            intrinsics: &s.intrinsics,
            rotation: &s.rotation,
            translation: &s.translation,
            reprojection_rms: s.reprojection_rms,
            plane: s.plane.as_ref(),
        }
    }
}

result::camera_result_class!(PySolution, {
    /// The homography used, plane (x, y, 1) to pixels, unit Frobenius norm.
    #[getter(H)]
    fn h<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat3(py, &self.inner.homography)
    }
    /// The conditioning kappa of the paper's 2x2 system (eq. 10/11), in [0, 1]: 0 means the
    /// plane is parallel to a camera axis; relative errors in f grow like 1 / kappa.
    #[getter]
    fn conditioning(&self) -> f64 {
        self.inner.conditioning
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Solution(f={}, alpha={}, fx={}, fy={}, principal_point=({}, {}), \
             rvec={}, t={}, reprojection_error={}, conditioning={})",
            g(s.intrinsics.f),
            g(s.intrinsics.alpha),
            g(s.intrinsics.fx()),
            g(s.intrinsics.fy()),
            g(s.intrinsics.cx),
            g(s.intrinsics.cy),
            fmt_vec(&s.rvec()),
            fmt_vec(&s.translation),
            g(s.reprojection_rms),
            g(s.conditioning),
        )
    }
});

/// Focal length, aspect ratio and pose from N >= 4 coplanar points (Hu, Lei & Wu 2001).
#[pyfunction]
#[pyo3(signature = (object_points, image_points, principal_point=None, image_size=None, *, degeneracy_tol=Given::ABSENT, planarity_tol=Given::ABSENT))]
#[pyo3(
    text_signature = "(object_points, image_points, principal_point=None, image_size=None, *, degeneracy_tol=1e-06, planarity_tol=0.0001)"
)]
fn solve_p4p(
    py: Python<'_>,
    object_points: &Bound<'_, PyAny>,
    image_points: &Bound<'_, PyAny>,
    principal_point: Option<&Bound<'_, PyAny>>,
    image_size: Option<&Bound<'_, PyAny>>,
    degeneracy_tol: Given<'_>,
    planarity_tol: Given<'_>,
) -> PyResult<PySolution> {
    guard(py, "solve_p4p", || {
        let opts = solve_options(py, &degeneracy_tol, &planarity_tol)?;
        let object = read_object_points(py, object_points)?;
        let image = read_image_points(py, image_points)?;
        let pp = crate::convert::principal_point(py, principal_point, image_size)?;
        let run = || planecam::solve_p4p(object.points(), &image, pp, &opts, &Never);
        let result = if image.len() >= DETACH_MIN_POINTS {
            py.detach(run)
        } else {
            run()
        };
        result
            .map(|inner| PySolution { inner })
            .map_err(|e| to_py_err(py, e))
    })
}

/// The homography H (3, 3) taking plane points (x, y, 1) to pixels: exact for 4 points,
/// normalized DLT for more. Unit Frobenius norm, sign not fixed.
#[pyfunction]
fn homography<'py>(
    py: Python<'py>,
    object_points: &Bound<'py, PyAny>,
    image_points: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    guard(py, "homography", || {
        let object = match read_object_points(py, object_points)? {
            ObjectArray::Plane(o) => o,
            ObjectArray::Space(_) => {
                return Err(to_py_err(
                    py,
                    Error::Shape {
                        arg: Arg::ObjectPoints,
                        expected: "an (N, 2) array of plane coordinates",
                        got: "(N, 3)".into(),
                    },
                ))
            }
        };
        let image = read_image_points(py, image_points)?;
        let run = || planecam::find_homography(&object, &image);
        let result = if image.len() >= DETACH_MIN_POINTS {
            py.detach(run)
        } else {
            run()
        };
        result.map(|h| mat3(py, &h)).map_err(|e| to_py_err(py, e))
    })
}

/// Registers the solver, its result class and the homography.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySolution>()?;
    m.add_function(wrap_pyfunction!(solve_p4p, m)?)?;
    m.add_function(wrap_pyfunction!(homography, m)?)?;
    Ok(())
}
