"""The real photos (tests/data/corners.json): with the reference principal point, well-tilted
views give f near the multi-view calibration, and weak views are flagged rather than guessed."""

from __future__ import annotations

import numpy as np
import planecam as pc
from conftest import REFERENCE


def solve_all(corners):
    obj = np.asarray(corners["object_points"])
    for name, v in sorted(corners["views"].items()):
        fx, fy, cx, cy = REFERENCE["left" if name.startswith("left") else "right"]
        try:
            yield name, fx, pc.solve_p4p(obj, v["image_points"], principal_point=(cx, cy))
        except pc.NoRealSolutionError as e:
            yield name, fx, e


def test_well_conditioned_views_agree_with_the_calibration(corners):
    good = [
        (n, fx, s)
        for n, fx, s in solve_all(corners)
        if isinstance(s, pc.Solution) and s.conditioning > 0.05
    ]
    assert len(good) >= 6
    for name, fx, s in good:
        # A single view, lens distortion ignored: within 10% of the 18-view calibration.
        assert abs(s.f - fx) / fx < 0.10, (name, s.f)
        assert abs(s.alpha - 1.0) < 0.02, (name, s.alpha)
        assert s.reprojection_error < 0.25


def test_every_view_either_solves_with_subpixel_residuals_or_says_no_real_solution(corners):
    results = list(solve_all(corners))
    assert len(results) == 36
    failures = [n for n, _, s in results if isinstance(s, pc.NoRealSolutionError)]
    assert 0 < len(failures) < 12  # near fronto-parallel views: the paper's noted failure
    for _name, _fx, s in results:
        if isinstance(s, pc.Solution):
            assert s.reprojection_error < 0.25
