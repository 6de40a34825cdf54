//! The attributes every Python result class shares (a camera with a pose), written once.

use nalgebra::{Matrix3, Vector3};
use planecam::camera::Intrinsics;
use planecam::camera::INTRINSIC_NAMES;
use planecam::refine::{Mode, Modes};
use planecam::PlaneFrame;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A borrowed view of a result's camera and pose.
pub(crate) struct CameraView<'a> {
    pub intrinsics: &'a Intrinsics,
    pub rotation: &'a Matrix3<f64>,
    pub translation: &'a Vector3<f64>,
    pub reprojection_rms: f64,
    pub plane: Option<&'a PlaneFrame>,
}

/// Implemented by the result classes; [`camera_result_class`] builds their shared getters on it.
pub(crate) trait HasCamera {
    fn camera(&self) -> CameraView<'_>;
}

/// `#[pymethods]` for a result class: the shared getters (f, alpha, fx, fy, principal_point,
/// K, R, t, rvec, reprojection_error, plane_origin, plane_axes) followed by the class's own.
macro_rules! camera_result_class {
    ($ty:ident, { $($extra:tt)* }) => {
        #[pymethods]
        impl $ty {
            /// Focal length in pixels (= fx).
            #[getter]
            fn f(&self) -> f64 {
                self.camera().intrinsics.f
            }
            /// Pixel aspect ratio fy / fx.
            #[getter]
            fn alpha(&self) -> f64 {
                self.camera().intrinsics.alpha
            }
            /// Horizontal focal length in pixels (= f).
            #[getter]
            fn fx(&self) -> f64 {
                self.camera().intrinsics.fx()
            }
            /// Vertical focal length in pixels (= alpha f).
            #[getter]
            fn fy(&self) -> f64 {
                self.camera().intrinsics.fy()
            }
            /// The principal point (cx, cy) used.
            #[getter]
            fn principal_point(&self) -> (f64, f64) {
                let k = self.camera().intrinsics;
                (k.cx, k.cy)
            }
            /// The calibration matrix [[f, 0, cx], [0, alpha f, cy], [0, 0, 1]].
            #[getter(K)]
            fn k<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
                crate::convert::mat3(py, &self.camera().intrinsics.k())
            }
            /// World-to-camera rotation (3, 3).
            #[getter(R)]
            fn r<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
                crate::convert::mat3(py, self.camera().rotation)
            }
            /// World-to-camera translation (3,).
            #[getter]
            fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                crate::convert::vec3(py, self.camera().translation)
            }
            /// The rotation as an axis-angle vector (OpenCV rvec).
            #[getter]
            fn rvec<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                crate::convert::vec3(py, &planecam::rotation::rotation_to_rvec(self.camera().rotation))
            }
            /// RMS reprojection error over the input points, pixels.
            #[getter]
            fn reprojection_error(&self) -> f64 {
                self.camera().reprojection_rms
            }
            /// For (N, 3) object points: the origin of the fitted plane frame (the centroid);
            /// None otherwise.
            #[getter]
            fn plane_origin<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
                self.camera().plane.map(|p| crate::convert::vec3(py, &p.origin))
            }
            /// For (N, 3) object points: the plane frame's axes as columns (two in-plane axes,
            /// then the normal); plane coordinates are axes.T @ (X - origin). None otherwise.
            #[getter]
            fn plane_axes<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
                self.camera().plane.map(|p| crate::convert::mat3(py, &p.axes))
            }

            $($extra)*
        }
    };
}

pub(crate) use camera_result_class;

/// Implemented by the result classes built on an estimate (`Estimate`, `RobustEstimate`);
/// [`estimate_result_class`] builds their shared getters on it.
pub(crate) trait HasEstimate {
    fn estimate(&self) -> &planecam::Estimate;
}

/// The camera view of an estimate.
pub(crate) fn estimate_view(e: &planecam::Estimate) -> CameraView<'_> {
    CameraView {
        intrinsics: &e.intrinsics,
        rotation: &e.rotation,
        translation: &e.translation,
        reprojection_rms: e.reprojection_rms,
        plane: e.plane.as_ref(),
    }
}

/// `#[pymethods]` for a result class built on an estimate: the camera getters, then dist,
/// modes, pixel_sigma, std, covariance, converged, start and warnings, then the class's own.
macro_rules! estimate_result_class {
    ($ty:ident, { $($extra:tt)* }) => {
        $crate::result::camera_result_class!($ty, {
            /// Distortion coefficients (k1, k2, p1, p2, k3), OpenCV's order (zeros without
            /// distortion).
            #[getter]
            fn dist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                Array1::from_iter(self.estimate().distortion.to_array()).into_pyarray(py)
            }
            /// How each intrinsic was treated: {"f": "free", "cx": "prior", "k3": "fixed", ...}.
            #[getter]
            fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                $crate::result::modes_dict(py, &self.estimate().modes)
            }
            /// The pixel noise (px per coordinate) behind the covariance: the given sigma, or
            /// the estimate from the residuals; NaN when it could not be estimated.
            #[getter]
            fn pixel_sigma(&self) -> f64 {
                self.estimate().pixel_sigma
            }
            /// Standard deviations by name: f, alpha (px, ratio), cx, cy (px), k1, k2, p1, p2,
            /// k3, rx, ry, rz (rad, about the camera axes), tx, ty, tz (object units). 0 for
            /// fixed parameters, NaN where undetermined.
            #[getter]
            fn std<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                let d = PyDict::new(py);
                for (name, v) in planecam::estimate::PARAM_NAMES.iter().zip(self.estimate().std()) {
                    d.set_item(*name, v)?;
                }
                Ok(d)
            }
            /// Covariance (15, 15) of (f, alpha, cx, cy, k1, k2, p1, p2, k3, rx, ry, rz, tx, ty,
            /// tz), the order of `std`.
            #[getter]
            fn covariance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
                let c = &self.estimate().covariance;
                Array2::from_shape_fn((15, 15), |(i, j)| c[(i, j)]).into_pyarray(py)
            }
            /// Whether the refinement met its convergence test.
            #[getter]
            fn converged(&self) -> bool {
                self.estimate().converged
            }
            /// How the refinement started: "linear", "fixed_alpha", "fallback" or "homography".
            #[getter]
            fn start(&self) -> &'static str {
                self.estimate().start.name()
            }
            /// Things the caller should know (fallback start used, no noise estimate, ...).
            #[getter]
            fn warnings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
                PyTuple::new(py, &self.estimate().warnings)
            }

            $($extra)*
        });
    };
}

pub(crate) use estimate_result_class;

/// The modes of the intrinsics by name, as the Python results show them.
pub(crate) fn modes_dict<'py>(py: Python<'py>, modes: &Modes) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, mode) in INTRINSIC_NAMES.iter().zip(modes.0) {
        let m = match mode {
            Mode::Fixed => "fixed",
            Mode::Free => "free",
            Mode::Prior { .. } | Mode::LogPrior { .. } => "prior",
        };
        d.set_item(*name, m)?;
    }
    Ok(d)
}
