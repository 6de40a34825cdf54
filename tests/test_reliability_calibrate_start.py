"""Issue 22: a calibration must not depend on its worst views. 1000 views of an 8 x 6 board
whose image spans from 384 px down to 20 px (geometric spacing: most boards are small), f = 800,
square pixels, the principal point at the image centre, 1 px of Gaussian noise, fixed seeds.

With the principal point given, the calibration finds f = 802 at an RMS of 1.366 px. Estimated
freely, Zhang's closed form starts at f = 208 (the small boards' homographies are mostly noise)
and the refinement stops at f = 729 +- 7 at an RMS of 1.59 px: a wrong minimum, 10 std from the
truth (seeds 2 and 3 stop at f = 822 and 825, 4 std off, reported converged). The core's start
is to be made robust (weighting the views, or several starts keeping the lowest cost); until
then this test is an expected failure."""

from __future__ import annotations

import numpy as np
import planecam as pc
import pytest
from conftest import project, rodrigues
from planecam.detect import board_points

F = 800.0
SIZE = (640, 480)
PP = ((SIZE[0] - 1) / 2, (SIZE[1] - 1) / 2)
PATTERN = (8, 6)


def mixed_views(n: int = 1000, seed: int = 1) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` views whose board spans geomspace(384, 20, n) px, each tilted 15 to 45 degrees,
    placed at random inside the image, with 1 px of noise."""
    rng = np.random.default_rng(seed)
    obj = board_points(PATTERN) - (np.array(PATTERN) - 1) / 2
    X = np.c_[obj, np.zeros(len(obj))]
    K = np.array([[F, 0, PP[0]], [0, F, PP[1]], [0, 0, 1]])
    views = []
    for span in np.geomspace(384, 20, n):
        while True:
            axis = rng.normal(size=3)
            axis[2] *= 0.3
            R = rodrigues(axis / np.linalg.norm(axis) * np.radians(rng.uniform(15, 45)))
            z = F * (PATTERN[0] - 1) / span
            margin = 0.75 * span
            u = rng.uniform(margin, SIZE[0] - margin) if SIZE[0] > 2 * margin else PP[0]
            v = rng.uniform(margin, SIZE[1] - margin) if SIZE[1] > 2 * margin else PP[1]
            t = np.array([(u - PP[0]) * z / F, (v - PP[1]) * z / F, z])
            if np.all((X @ R.T + t)[:, 2] > 0):
                q = project(K, R, t, X)
                if q.min() > 0 and q[:, 0].max() < SIZE[0] and q[:, 1].max() < SIZE[1]:
                    break
        views.append((obj, q + rng.normal(0, 1.0, q.shape)))
    return views


@pytest.fixture(scope="module")
def views_and_reference() -> tuple[list[tuple[np.ndarray, np.ndarray]], pc.Calibration]:
    views = mixed_views()
    return views, pc.calibrate(views, SIZE, principal_point=PP)


def test_the_reference_with_the_principal_point_given_is_right(views_and_reference):
    """The yardstick of the test below: with the principal point given, f is right."""
    _, ref = views_and_reference
    assert abs(ref.f - F) <= 3 * ref.std["f"]
    assert ref.rms < 1.4


@pytest.mark.xfail(strict=True, reason="issue 22: calibrate start depends on its worst views")
def test_the_calibration_of_mixed_board_sizes_does_not_depend_on_its_worst_views(
    views_and_reference,
):
    views, ref = views_and_reference
    c = pc.calibrate(views, SIZE)
    assert abs(c.f - F) <= 3 * c.std["f"], f"f = {c.f:.1f} +- {c.std['f']:.1f}"
    assert c.rms <= 1.02 * ref.rms, f"RMS {c.rms:.4f} px, {ref.rms:.4f} with the principal point"
