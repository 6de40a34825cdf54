"""``estimate_robust`` with lines, circles and points off the plane (issue 18): each line or
circle one element, a mislabelled line or a wrong circle an outlier as a whole; the camera that
of ``estimate`` on the clean elements; the rate of found outliers on noisy simulated broadcast
frames; the errors of bad input."""

from __future__ import annotations

from typing import Any

import numpy as np
import planecam as pc
import pytest
from planecam.pitch import PitchObservations


def _kwargs(o: PitchObservations) -> dict[str, Any]:
    kw = o.estimate_kwargs()
    if kw.get("off_plane") is None:
        kw.pop("off_plane")
    return kw


def _plane_lines(kw: dict[str, Any]) -> list[int]:
    return [i for i, (seg, _) in enumerate(kw["lines"]) if np.shape(seg) == (2, 2)]


def _exact_frame() -> PitchObservations:
    """A noise-free, distortion-free frame with the principal point at the centre (the
    estimate's prior mean: exact recovery) showing 8 or more plane lines and a circle."""
    for o in pc.simulate_pitch_frames(4, 40, noise=0.0, distortion=False, principal_point="centre"):
        kw = _kwargs(o)
        if len(_plane_lines(kw)) >= 8 and kw["circles"]:
            return o
    raise AssertionError("no frame")


def test_mislabelled_lines_and_a_wrong_circle_are_outliers_on_an_exact_frame() -> None:
    o = _exact_frame()
    kw = _kwargs(o)
    plane = _plane_lines(kw)
    lines = list(kw["lines"])
    circles = list(kw["circles"])
    # Two lines given the segments of two others, the first circle moved 11 m along x.
    bad = {plane[0]: plane[3], plane[5]: plane[1]}
    for i, j in bad.items():
        lines[i] = (lines[j][0], lines[i][1])
    centre, radius, pixels = circles[0]
    circles[0] = (np.asarray(centre) + [11.0, 0.0], radius, pixels)
    wrong = dict(kw, lines=lines, circles=circles)
    r = pc.estimate_robust(**wrong, seed=1)
    assert r.inlier_lines.dtype == np.bool_
    np.testing.assert_array_equal(r.inlier_lines, [i not in bad for i in range(len(lines))])
    np.testing.assert_array_equal(r.inlier_circles, [k != 0 for k in range(len(circles))])
    assert r.inlier_off_plane.shape == (0,) and r.inliers.shape == (0,)
    assert r.n_inliers == len(lines) - 2 + len(circles) - 1
    # The camera: estimate on the clean elements (in their order), bit for bit.
    clean = dict(
        kw,
        lines=[ln for i, ln in enumerate(lines) if i not in bad],
        circles=circles[1:],
    )
    e = pc.estimate(**clean)
    assert r.f == e.f
    np.testing.assert_array_equal(r.R, e.R)
    np.testing.assert_array_equal(r.t, e.t)
    truth = o.truth
    assert truth is not None
    assert abs(r.f / truth.K[0, 0] - 1) < 1e-8
    assert np.abs(r.R - truth.R).max() < 1e-8
    # Deterministic for a seed; the clean frame is all inliers.
    again = pc.estimate_robust(**wrong, seed=1)
    assert again.f == r.f and again.samples == r.samples
    np.testing.assert_array_equal(again.inlier_lines, r.inlier_lines)
    every = pc.estimate_robust(**kw)
    assert every.inlier_lines.all() and every.inlier_circles.all()
    assert "n_inliers=" in repr(r)


def test_wrong_elements_are_found_on_noisy_broadcast_frames() -> None:
    """1 px noise, the lens of the broadcast generator, the principal point drawn from its
    prior; frames with 7 or more plane lines; one line given another's segment and, where
    there is one, the first circle moved 11 m. Measured: the wrong elements found in 197 of
    the first 200 such frames of seed 0 (98.5 %; one frame without a model, the others two
    lines of a parallel pair that swap), 0.3 % of the correct elements called outliers."""
    rng = np.random.default_rng(5)
    found = total = false_outliers = correct = 0
    for o in pc.simulate_pitch_frames(0, 400):
        kw = _kwargs(o)
        plane = _plane_lines(kw)
        if len(plane) < 7:
            continue
        i, j = rng.choice(plane, 2, replace=False)
        lines = list(kw["lines"])
        lines[i] = (lines[j][0], lines[i][1])
        circles = list(kw["circles"])
        if circles:
            centre, radius, pixels = circles[0]
            circles[0] = (np.asarray(centre) + [11.0, 0.0], radius, pixels)
        total += 1
        try:
            r = pc.estimate_robust(**dict(kw, lines=lines, circles=circles))
        except (pc.NoModelError, pc.NoRealSolutionError, pc.DegenerateError):
            continue  # a miss
        found += (not r.inlier_lines[i]) and not (circles and r.inlier_circles[0])
        ok_lines = np.delete(r.inlier_lines, i)
        ok_circles = r.inlier_circles[1:]
        false_outliers += int((~ok_lines).sum() + (~ok_circles).sum())
        correct += len(ok_lines) + len(ok_circles)
        if total == 200:
            break
    assert total == 200
    assert found / total >= 0.95, found / total
    assert false_outliers / correct <= 0.02, false_outliers / correct


def test_bad_input_is_a_typed_error_naming_the_element() -> None:
    kw = _kwargs(_exact_frame())
    lines, circles = kw["lines"], kw["circles"]
    with pytest.raises(pc.InvalidInputError, match=r"^scores are taken for points only"):
        pc.estimate_robust(**kw, scores=np.ones(3))
    with pytest.raises(pc.InvalidInputError, match=r"add 2 more"):
        pc.estimate_robust(image_size=kw["image_size"], lines=lines[:2], circles=circles)
    short = list(lines)
    short[2] = (short[2][0], short[2][1][:1])
    with pytest.raises(pc.InvalidInputError, match=r"^lines\[2\]: needs at least 2 pixels"):
        pc.estimate_robust(**dict(kw, lines=short))
    flat = list(circles)
    flat[0] = (flat[0][0], flat[0][1], np.zeros(4))
    with pytest.raises(pc.InvalidInputError, match=r"^circles\[0\]: pixels must be an \(M, 2\)"):
        pc.estimate_robust(**dict(kw, circles=flat))
    n = len(lines) + len(circles)
    with pytest.raises(pc.InvalidInputError, match=rf"of elements\) \({n}\); got {n + 1}"):
        pc.estimate_robust(**kw, min_inliers=n + 1)
    with pytest.raises(pc.InvalidInputError, match=r"^image_points"):
        pc.estimate_robust(object_points=np.zeros((4, 2)), lines=lines)
