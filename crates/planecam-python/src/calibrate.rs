//! Bindings of the multi-view calibration (`planecam::calibrate`): conversion only.

use nalgebra::{Matrix3, Vector2, Vector3};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::IntoPyArray;
use planecam::calibrate::{linear_start, prepare_views, ObjectPoints, StartOptions, View};
use planecam::{Arg, Error};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::{read_image_points, read_object_points, read_pair, to_py_err};

/// Reads the per-view arrays; an unreadable array is an error naming its view.
fn read_views(
    py: Python<'_>,
    object_points: &Bound<'_, PyAny>,
    image_points: &Bound<'_, PyAny>,
) -> PyResult<(Vec<crate::ObjectPoints>, Vec<Vec<Vector2<f64>>>)> {
    let objs: Vec<Bound<'_, PyAny>> = object_points.extract()?;
    let imgs: Vec<Bound<'_, PyAny>> = image_points.extract()?;
    if objs.len() != imgs.len() {
        return Err(to_py_err(
            py,
            Error::InvalidValue {
                arg: Arg::Views,
                problem: format!(
                    "have {} object point arrays but {} image point arrays: give one of each \
                     per view",
                    objs.len(),
                    imgs.len()
                ),
            },
        ));
    }
    let tag = |i: usize, err: PyErr| -> PyErr {
        let msg = err.value(py).to_string();
        to_py_err(
            py,
            Error::InvalidValue {
                arg: Arg::Views,
                problem: format!("[{i}]: {msg}"),
            },
        )
    };
    let mut o = Vec::with_capacity(objs.len());
    let mut q = Vec::with_capacity(objs.len());
    for (i, (a, b)) in objs.iter().zip(&imgs).enumerate() {
        o.push(read_object_points(py, a).map_err(|e| tag(i, e))?);
        q.push(read_image_points(py, b).map_err(|e| tag(i, e))?);
    }
    Ok((o, q))
}

fn stack3(ms: &[Option<Matrix3<f64>>]) -> Array3<f64> {
    Array3::from_shape_fn((ms.len(), 3, 3), |(v, i, j)| {
        ms[v].map_or(f64::NAN, |m| m[(i, j)])
    })
}

/// The closed-form start of a calibration (see `planecam.calibrate_start`).
#[pyfunction]
#[pyo3(signature = (object_points, image_points, image_size, *, principal_point=None, fix_alpha=None, planarity_tol=planecam::DEFAULT_PLANARITY_TOL, degeneracy_tol=planecam::DEFAULT_DEGENERACY_TOL))]
fn _calibration_start<'py>(
    py: Python<'py>,
    object_points: &Bound<'py, PyAny>,
    image_points: &Bound<'py, PyAny>,
    image_size: &Bound<'py, PyAny>,
    principal_point: Option<&Bound<'py, PyAny>>,
    fix_alpha: Option<f64>,
    planarity_tol: f64,
    degeneracy_tol: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (objs, imgs) = read_views(py, object_points, image_points)?;
    let size = read_pair(py, Arg::ImageSize, image_size, "a pair (width, height)")?;
    let pp = principal_point
        .map(|p| read_pair(py, Arg::PrincipalPoint, p, "a pair (cx, cy)"))
        .transpose()?;
    let views: Vec<View<'_>> = objs
        .iter()
        .zip(&imgs)
        .map(|(o, q)| View {
            object: match o {
                crate::ObjectPoints::Plane(p) => ObjectPoints::Plane(p),
                crate::ObjectPoints::Space(p) => ObjectPoints::Space(p),
            },
            image: q,
        })
        .collect();
    let opts = StartOptions {
        principal_point: pp,
        fix_alpha,
        degeneracy_tol,
    };
    let run = || {
        let pv = prepare_views(&views, planarity_tol)?;
        let s = linear_start(&pv, size, &opts)?;
        let user: Vec<Option<(Matrix3<f64>, Vector3<f64>)>> = s
            .poses
            .iter()
            .zip(&pv)
            .map(|(p, v)| p.map(|(r, t)| v.pose_to_user(&r, &t)))
            .collect();
        Ok::<_, Error>((s, user))
    };
    let (s, user) = py.detach(run).map_err(|e| to_py_err(py, e))?;
    let d = PyDict::new(py);
    let k = &s.intrinsics;
    d.set_item("f", k.f)?;
    d.set_item("alpha", k.alpha)?;
    d.set_item("principal_point", (k.cx, k.cy))?;
    d.set_item("method", s.method.name())?;
    d.set_item("conditioning", s.conditioning)?;
    let rs: Vec<Option<Matrix3<f64>>> = user.iter().map(|p| p.map(|p| p.0)).collect();
    d.set_item("R", stack3(&rs).into_pyarray(py))?;
    let t = Array2::from_shape_fn((user.len(), 3), |(v, i)| {
        user[v].map_or(f64::NAN, |p| p.1[i])
    });
    d.set_item("t", t.into_pyarray(py))?;
    let rvecs = Array2::from_shape_fn((user.len(), 3), |(v, i)| {
        user[v].map_or(f64::NAN, |p| planecam::rotation::rotation_to_rvec(&p.0)[i])
    });
    d.set_item("rvecs", rvecs.into_pyarray(py))?;
    d.set_item("H", stack3(&s.homographies).into_pyarray(py))?;
    d.set_item(
        "view_rms",
        Array1::from_vec(s.view_rms.clone()).into_pyarray(py),
    )?;
    let failed = PyList::empty(py);
    for e in &s.failed {
        let view = match e {
            Error::InView { view, .. } => *view,
            _ => usize::MAX,
        };
        failed.append((view, e.innermost().to_string()))?;
    }
    d.set_item("failed", failed)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_calibration_start, m)?)
}
