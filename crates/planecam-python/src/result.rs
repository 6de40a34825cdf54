//! The attributes every Python result class shares (a camera with a pose), written once.

use nalgebra::{Matrix3, Vector3};
use planecam::camera::Intrinsics;
use planecam::PlaneFrame;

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
                crate::mat3(py, &self.camera().intrinsics.k())
            }
            /// World-to-camera rotation (3, 3).
            #[getter(R)]
            fn r<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
                crate::mat3(py, self.camera().rotation)
            }
            /// World-to-camera translation (3,).
            #[getter]
            fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                crate::vec3(py, self.camera().translation)
            }
            /// The rotation as an axis-angle vector (OpenCV rvec).
            #[getter]
            fn rvec<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                crate::vec3(py, &planecam::rotation::rotation_to_rvec(self.camera().rotation))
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
                self.camera().plane.map(|p| crate::vec3(py, &p.origin))
            }
            /// For (N, 3) object points: the plane frame's axes as columns (two in-plane axes,
            /// then the normal); plane coordinates are axes.T @ (X - origin). None otherwise.
            #[getter]
            fn plane_axes<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
                self.camera().plane.map(|p| crate::mat3(py, &p.axes))
            }

            $($extra)*
        }
    };
}

pub(crate) use camera_result_class;
