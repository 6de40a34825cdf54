"""Every bad input gives a typed exception (a ValueError) whose message names the argument and,
where there is one, the remedy."""

from __future__ import annotations

import pickle

import numpy as np
import planecam as pc
import pytest
from conftest import project, random_scene, rodrigues

PP = (255.5, 255.5)
K = np.array([[1000.0, 0, PP[0]], [0, 800.0, PP[1]], [0, 0, 1]])
SQUARE = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [0.3, 0.2], [-0.4, 0.5]], dtype=float)


def view(R, t=(0.1, -0.2, 6.0), obj=SQUARE):
    return obj, project(K, R, np.asarray(t, float), np.c_[obj, np.zeros(len(obj))])


GOOD = view(rodrigues([0.3, 0.4, 0.1]))


def test_class_hierarchy():
    for cls in (pc.InvalidInputError, pc.DegenerateError, pc.NoRealSolutionError):
        assert issubclass(cls, pc.PlanecamError)
    assert issubclass(pc.PlanecamError, ValueError)


@pytest.mark.parametrize(
    "obj, img, match, argument",
    [
        (
            SQUARE[:3],
            GOOD[1][:3],
            r"object_points has 3 point\(s\); at least 4 are needed",
            "object_points",
        ),
        (SQUARE, GOOD[1][:5], "object_points has 6 points but image_points has 5", "image_points"),
        (
            SQUARE.ravel(),
            GOOD[1],
            r"object_points must be an \(N, 2\) .* got shape \(12,\)",
            "object_points",
        ),
        (np.c_[SQUARE, SQUARE], GOOD[1], r"got shape \(6, 4\)", "object_points"),
        (
            SQUARE,
            GOOD[1][:, :1],
            r"image_points must be an \(N, 2\) array of pixels; got shape \(6, 1\)",
            "image_points",
        ),
        (SQUARE, [["a", "b"]] * 6, "image_points must be an array of numbers", "image_points"),
        (SQUARE, [[1, 2], [3]], "image_points must be an array of numbers", "image_points"),
    ],
)
def test_shape_and_count_errors(obj, img, match, argument):
    with pytest.raises(pc.InvalidInputError, match=match) as e:
        pc.solve_p4p(obj, img, principal_point=PP)
    assert e.value.argument == argument


@pytest.mark.parametrize(
    "value, word", [(np.nan, "NaN"), (np.inf, "infinite"), (-np.inf, "infinite")]
)
def test_non_finite_points_are_named_by_index(value, word):
    img = GOOD[1].copy()
    img[1, 0] = value
    with pytest.raises(pc.InvalidInputError, match=rf"^image_points\[1\] is {word}$"):
        pc.solve_p4p(GOOD[0], img, principal_point=PP)
    obj = GOOD[0].copy()
    obj[4, 1] = value
    with pytest.raises(pc.InvalidInputError, match=rf"^object_points\[4\] is {word}$"):
        pc.solve_p4p(obj, GOOD[1], principal_point=PP)


def test_principal_point_errors_say_what_to_pass():
    with pytest.raises(
        pc.InvalidInputError,
        match=r"principal_point is needed: pass principal_point=\(cx, cy\), or image_size",
    ):
        pc.solve_p4p(*GOOD)
    with pytest.raises(pc.InvalidInputError, match="both given"):
        pc.solve_p4p(*GOOD, principal_point=PP, image_size=(640, 480))
    with pytest.raises(
        pc.InvalidInputError, match=r"principal_point must be two finite numbers"
    ) as e:
        pc.solve_p4p(*GOOD, principal_point=(np.nan, 3.0))
    assert e.value.argument == "principal_point"
    with pytest.raises(
        pc.InvalidInputError, match=r"principal_point must be a pair \(cx, cy\); got shape \(3,\)"
    ):
        pc.solve_p4p(*GOOD, principal_point=(1.0, 2.0, 3.0))
    with pytest.raises(
        pc.InvalidInputError, match="image_size must be two positive finite numbers"
    ) as e:
        pc.solve_p4p(*GOOD, image_size=(640, -1))
    assert e.value.argument == "image_size"


def test_bad_tolerances():
    with pytest.raises(pc.InvalidInputError, match=r"degeneracy_tol must be a number in \[0, 1\]"):
        pc.solve_p4p(*GOOD, principal_point=PP, degeneracy_tol=float("nan"))
    with pytest.raises(pc.InvalidInputError, match="planarity_tol") as e:
        pc.solve_p4p(*GOOD, principal_point=PP, planarity_tol=-1.0)
    assert e.value.argument == "planarity_tol"
    # kappa lies in [0, 1]: a threshold above 1 would call every view degenerate.
    with pytest.raises(pc.InvalidInputError, match=r"got 1.5$") as e:
        pc.estimate(*GOOD, principal_point=PP, degeneracy_tol=1.5)
    assert e.value.argument == "degeneracy_tol"


def test_non_coplanar_3d_points():
    X = np.c_[GOOD[0], np.zeros(6)]
    X[2, 2] = 0.05
    with pytest.raises(
        pc.InvalidInputError, match="object_points are not coplanar.*raise planarity_tol"
    ) as e:
        pc.solve_p4p(X, GOOD[1], principal_point=PP)
    assert e.value.argument == "object_points"
    s = pc.solve_p4p(X, GOOD[1], principal_point=PP, planarity_tol=0.1)  # accepted when loosened
    assert np.isfinite(s.f)


def test_fronto_parallel_is_degenerate_not_a_huge_focal_length():
    for n in (4, 6):
        obj, img = view(rodrigues([0, 0, 0.7]), obj=SQUARE[:n])
        with pytest.raises(pc.DegenerateError, match="fronto-parallel.*tilt the target") as e:
            pc.solve_p4p(obj, img, principal_point=PP)
        assert e.value.reason == "fronto_parallel"
        assert e.value.axes == ("x", "y")
        assert e.value.conditioning < 1e-10


@pytest.mark.parametrize("axis, name", [([1, 0, 0], "x"), ([0, 1, 0], "y")])
def test_plane_parallel_to_one_axis_names_it_and_suggests_square_pixels(axis, name):
    obj, img = view(rodrigues(0.5 * np.array(axis, float)) @ rodrigues([0, 0, 0.3]))
    with pytest.raises(
        pc.DegenerateError,
        match=f'parallel to the camera {name} axis.*square pixels.*alpha="prior"',
    ) as e:
        pc.solve_p4p(obj, img, principal_point=PP)
    assert e.value.reason == f"parallel_to_{name}_axis"
    assert e.value.axes == (name,)


def test_collinear_repeated_and_through_centre():
    R = rodrigues([0.3, 0.4, 0.1])
    obj = SQUARE[:4].copy()
    obj[2] = (obj[0] + obj[1]) / 2
    with pytest.raises(
        pc.DegenerateError,
        match=r"object_points\[0\], object_points\[1\] and object_points\[2\] are collinear",
    ) as e:
        pc.solve_p4p(*view(R, obj=obj), principal_point=PP)
    assert e.value.reason == "collinear_points"
    obj = SQUARE[:4].copy()
    obj[3] = obj[1]
    with pytest.raises(
        pc.DegenerateError, match=r"object_points\[1\] and object_points\[3\] are the same point"
    ) as e:
        pc.solve_p4p(*view(R, obj=obj), principal_point=PP)
    assert e.value.reason == "repeated_points"
    # The camera centre on the object plane: t in the plane spanned by r1, r2.
    t = 0.3 * R[:, 0] + 0.1 * R[:, 1]
    obj = SQUARE * 0.2
    X = np.c_[obj, np.zeros(len(obj))]
    depth = (X @ R.T + t)[:, 2]
    shift = (3.0 - depth.min()) / R[2, 0]  # slide along r1 until every point is in front
    t = t + shift * R[:, 0]
    img = project(K, R, t, X)
    with pytest.raises(pc.DegenerateError, match="passes through the camera centre") as e:
        pc.solve_p4p(obj, img, principal_point=PP)
    assert e.value.reason == "plane_through_centre"


def test_swapped_correspondences():
    obj, img = GOOD[0][:4], GOOD[1][:4].copy()
    img[[1, 2]] = img[[2, 1]]
    with pytest.raises(pc.DegenerateError, match="same order") as e:
        pc.solve_p4p(obj, img, principal_point=PP)
    assert e.value.reason == "points_behind_camera"


def test_no_real_solution_carries_u_and_w():
    rng = np.random.default_rng(7)
    seen = 0
    for _ in range(300):
        sc = random_scene(rng, 4, f=1000.0, alpha=0.8, pp=PP, tilt=(0.1, 0.5))
        noisy = sc.img + rng.uniform(-2, 2, size=sc.img.shape)
        try:
            pc.solve_p4p(sc.obj, noisy, principal_point=PP)
        except pc.NoRealSolutionError as e:
            assert e.u <= 0 or e.w <= 0
            assert "no real solution" in str(e) and "u = 1/f^2" in str(e)
            seen += 1
        except pc.PlanecamError:
            pass
    assert seen >= 5


def test_errors_pickle_with_their_data():
    obj, img = view(rodrigues([0, 0, 0.7]))
    with pytest.raises(pc.DegenerateError) as e:
        pc.solve_p4p(obj, img, principal_point=PP)
    back = pickle.loads(pickle.dumps(e.value))
    assert type(back) is pc.DegenerateError
    assert back.reason == "fronto_parallel" and str(back) == str(e.value)
