"""Lines, circles and points off the plane as observations of ``estimate`` (issue 18):
exact recovery on simulated broadcast frames of the soccer pitch, the coverage of f, the
per-element residuals and the errors of bad input."""

from __future__ import annotations

import math

import numpy as np
import planecam as pc
import pytest
from planecam.pitch import soccer_pitch

PITCH = soccer_pitch()


def _visible(frame: pc.BroadcastFrame, x: np.ndarray) -> np.ndarray:
    """Pixels (K, 2) of the points (K, 3) of the pitch frame that are visible in `frame`
    (in front of the camera and inside the image); NaN rows for the others."""
    xc = x @ frame.R.T + frame.t
    out = np.full((len(x), 2), np.nan)
    front = xc[:, 2] > 1e-3
    if front.any():
        k = np.array(
            [
                [frame.f, 0, frame.principal_point[0]],
                [0, frame.alpha * frame.f, frame.principal_point[1]],
                [0, 0, 1],
            ]
        )
        q = pc.project_points(x[front], k, frame.dist, frame.R, frame.t)
        w, h = frame.image_size
        inside = (q[:, 0] >= 0) & (q[:, 0] <= w - 1) & (q[:, 1] >= 0) & (q[:, 1] <= h - 1)
        rows = np.flatnonzero(front)
        out[rows[inside]] = q[inside]
    return out


def _spread(q: np.ndarray, n: int) -> np.ndarray:
    """`n` of the visible pixels evenly spread (the visible ends and interior points)."""
    q = q[~np.isnan(q[:, 0])]
    if len(q) <= n:
        return q
    return q[np.round(np.linspace(0, len(q) - 1, n)).astype(int)]


def field(
    frame: pc.BroadcastFrame,
    rng: np.random.Generator | None = None,
    noise: float = 0.0,
    per_line: int = 4,
    per_circle: int = 8,
) -> tuple[list, list, tuple[np.ndarray, np.ndarray] | None]:
    """The frame's visible pitch lines (posts and crossbars as 3-D lines), circles and arcs and
    goal-post points off the plane, sampled along their visible parts, with `noise` px."""

    def noisy(q: np.ndarray) -> np.ndarray:
        return q if rng is None else q + rng.normal(0.0, noise, q.shape)

    lines = []
    for seg in PITCH.segments.values():
        s = np.linspace(0.0, 1.0, 300)[:, None]
        q = _spread(_visible(frame, seg[0] + s * (seg[1] - seg[0])), per_line)
        if len(q) >= 2 and np.ptp(q, axis=0).max() > 20:
            lines.append((seg if seg[:, 2].any() else seg[:, :2], noisy(q)))
    circles = []
    for arc in PITCH.arcs.values():
        q = _spread(_visible(frame, arc.points(400)), per_circle)
        if len(q) >= 3 and np.ptp(q, axis=0).max() > 20:
            circles.append((arc.centre[:2], arc.radius, noisy(q)))
    off = np.array([v for v in PITCH.keypoints.values() if v[2] != 0.0])
    q = _visible(frame, off)
    keep = ~np.isnan(q[:, 0])
    off_plane = (off[keep], noisy(q[keep])) if keep.any() else None
    return lines, circles, off_plane


def frames(n: int, seed: int = 0, principal_point: str = "centre") -> list[pc.BroadcastFrame]:
    """Broadcast frames at 1920 x 1080 without distortion; the principal point at the image
    centre (exact recovery: the prior's mean is the truth) or drawn from the prior."""
    return pc.simulate_broadcast(
        seed, n, image_size=(1920, 1080), distortion=False, principal_point=principal_point
    )


def assert_exact(e: pc.Estimate, fr: pc.BroadcastFrame, what: str) -> None:
    assert abs(e.f / fr.f - 1) < 1e-8, (what, e.f, fr.f)
    assert np.abs(e.R - fr.R).max() < 1e-8, what
    assert np.linalg.norm(e.t - fr.t) < 1e-8 * np.linalg.norm(fr.t), what


def test_exact_recovery_from_lines_circles_and_off_plane_points() -> None:
    done = {"lines": 0, "circles": 0, "off_plane": 0, "points": 0}
    for fr in frames(60, seed=3):
        lines, circles, off_plane = field(fr)
        plane_lines = [ln for ln in lines if ln[0].shape == (2, 2)]
        if len(plane_lines) < 5:
            continue
        size = fr.image_size
        try:
            e = pc.estimate(image_size=size, lines=lines)
        except pc.DegenerateError:
            continue  # e.g. the touch line, the middle line and parallels only
        assert_exact(e, fr, "lines")
        assert all(r["rms"] < 1e-6 for r in e.element_residuals)
        assert [r["kind"] for r in e.element_residuals] == ["line"] * len(lines)
        done["lines"] += 1
        if circles:
            e = pc.estimate(image_size=size, lines=lines, circles=circles)
            assert_exact(e, fr, "circles + lines")
            assert e.element_residuals[-1]["kind"] == "circle"
            done["circles"] += 1
        if off_plane is not None:
            e = pc.estimate(image_size=size, lines=lines, off_plane=off_plane)
            assert_exact(e, fr, "lines + off-plane")
            assert e.element_residuals[-1]["kind"] == "off_plane"
            done["off_plane"] += 1
        e = pc.estimate(fr.object_points, fr.image_points_exact, image_size=size, lines=lines[:2])
        assert_exact(e, fr, "points + lines")
        assert e.element_residuals[0] == {
            "kind": "points",
            "index": 0,
            "rms": e.element_residuals[0]["rms"],
            "count": len(fr.object_points),
        }
        done["points"] += 1
    assert min(done.values()) >= 3, done


def test_f_is_covered_by_two_std_on_noisy_frames() -> None:
    rng = np.random.default_rng(11)
    inside = total = 0
    # The principal point drawn from the prior that estimate assumes (at the centre, the prior
    # would be right by construction and the std too wide: 97.8 % on 1000 frames).
    for fr in frames(420, seed=5, principal_point="prior"):
        lines, circles, _ = field(fr, rng, noise=1.0)
        if sum(ln[0].shape == (2, 2) for ln in lines) < 4:
            continue
        try:
            e = pc.estimate(image_size=fr.image_size, lines=lines, circles=circles)
        except (pc.DegenerateError, pc.NoRealSolutionError):
            continue
        std = e.std["f"]
        if not math.isfinite(std):
            continue
        total += 1
        inside += abs(e.f - fr.f) <= 2 * std
        if total == 300:
            break
    assert total == 300, total
    assert 0.92 <= inside / total <= 0.98, inside / total


def good_field() -> tuple[pc.BroadcastFrame, list, list]:
    for fr in frames(60, seed=3):
        lines, circles, _ = field(fr)
        if len(lines) >= 5 and circles:
            return fr, lines, circles
    raise AssertionError("no frame")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda ls, cs: ls.__setitem__(3, (ls[3][0], ls[3][1][:1])),
            "lines[3]: needs at least 2 pixels; got 1",
        ),
        (
            lambda ls, cs: ls.__setitem__(1, (np.zeros((2, 2)), ls[1][1])),
            "lines[1]: its segment has zero length",
        ),
        (
            lambda ls, cs: cs.__setitem__(0, (cs[0][0], 0.0, cs[0][2])),
            "circles[0]: needs a positive, finite radius; got 0",
        ),
        (
            lambda ls, cs: cs.__setitem__(0, (cs[0][0], cs[0][1], cs[0][2][:2])),
            "circles[0]: needs at least 3 pixels; got 2",
        ),
        (lambda ls, cs: ls[0][1].__setitem__((1, 0), np.nan), "lines[0]: pixel 1 is NaN"),
        (
            lambda ls, cs: ls.__setitem__(2, (np.zeros(3), ls[2][1])),
            "lines[2]: segment must be a (2, 2) array",
        ),
        (
            lambda ls, cs: ls.__setitem__(2, (ls[2][0],)),
            "lines[2]: must be a tuple (segment, pixels)",
        ),
        (
            lambda ls, cs: cs.__setitem__(0, (cs[0][0], "big", cs[0][2])),
            "circles[0]: radius must be a number",
        ),
    ],
)
def test_bad_elements_raise_naming_the_element(change, message) -> None:  # type: ignore[no-untyped-def]
    fr, lines, circles = good_field()
    lines = [(s.copy(), q.copy()) for s, q in lines]
    circles = [(c.copy(), r, q.copy()) for c, r, q in circles]
    change(lines, circles)
    with pytest.raises(pc.InvalidInputError) as e:
        pc.estimate(image_size=fr.image_size, lines=lines, circles=circles)
    assert str(e.value).startswith(message), str(e.value)


def test_too_little_is_a_typed_error_saying_what_is_missing() -> None:
    fr, lines, circles = good_field()
    plane = [ln for ln in lines if ln[0].shape == (2, 2)]
    with pytest.raises(pc.InvalidInputError, match=r"3 line\(s\) on the plane.*add 1 more"):
        pc.estimate(image_size=fr.image_size, lines=plane[:3], circles=circles)
    with pytest.raises(pc.InvalidInputError, match="object_points is needed"):
        pc.estimate(image_size=fr.image_size)
    star = [
        (
            np.array([[0.0, 0.0], [math.cos(a), math.sin(a)]]),
            np.array([[10.0 + 5 * k, 10.0], [20.0 + 5 * k, 30.0 + k]]),
        )
        for k, a in enumerate([0.1, 0.7, 1.3, 2.0])
    ]
    with pytest.raises(pc.DegenerateError) as e:
        pc.estimate(image_size=(640, 480), lines=star)
    assert e.value.reason == "elements_not_in_general_position"


def test_a_mislabelled_line_never_returns_a_camera_at_infinity():
    """A line given the segment of its mirror image (Small rect. right -> left) fits best
    with the camera walked off towards infinity (f 2e161 px before the check): the
    refinement's answer is refused and the start returned, not converged, with a warning
    that points at the mislabelled element."""
    import json

    from conftest import EXAMPLES
    from planecam.broadcast import pitch_observations
    from planecam.pitch import PitchCamera, soccer_pitch

    truth = json.loads((EXAMPLES / "broadcast" / "truth.json").read_text())
    cam = PitchCamera(
        np.array(truth["K"]),
        np.array(truth["R"]),
        np.array(truth["t"]),
        np.array(truth["dist"]),
        (1280, 720),
    )
    template = soccer_pitch()
    obs = pitch_observations(cam, template, np.random.default_rng(5), noise=0.3)
    lines = []
    for name, _, px in obs.lines:
        name = "Small rect. left main" if name == "Small rect. right main" else name
        seg = template.segments[name]
        lines.append((seg if seg[:, 2].any() else seg[:, :2], px))
    circles = [
        (template.arcs[c[0]].centre[:2], template.arcs[c[0]].radius, c[3]) for c in obs.circles
    ]
    e = pc.estimate(image_size=(1280, 720), lines=lines, circles=circles, sigma=0.5)
    f_true = truth["K"][0][0]
    assert 0.1 < e.f / f_true < 10, e.f
    assert np.linalg.norm(e.t) < 1e3
    assert not e.converged
    assert any("estimate_robust" in w for w in e.warnings), e.warnings


LAYOUTS = ["fortran", "strided", "reversed", "float32", "list", "readonly"]


@pytest.mark.parametrize("layout", LAYOUTS)
def test_elements_in_any_array_layout_give_the_same_camera(layout: str) -> None:
    """Segments, centres and pixels are read by value whatever their memory layout or dtype
    (C-ordered float64 arrays are copied directly, everything else through numpy.asarray)."""
    fr, lines, circles = good_field()

    def lay(a: np.ndarray) -> object:
        a = np.asarray(a, dtype=np.float64)
        if layout == "fortran":
            return np.asfortranarray(a)
        if layout == "strided":
            wide = np.zeros((a.shape[0], 2 * a.shape[1]) if a.ndim == 2 else 2 * a.shape[0])
            if a.ndim == 2:
                wide[:, ::2] = a
                return wide[:, ::2]
            wide[::2] = a
            return wide[::2]
        if layout == "reversed":
            return np.ascontiguousarray(a[::-1])[::-1]
        if layout == "float32":
            return a.astype(np.float32)
        if layout == "list":
            return a.tolist()
        b = a.copy()
        b.setflags(write=False)
        return b

    if layout == "float32":  # float32 rounds the values: compare with the rounded input

        def f32(a: np.ndarray) -> np.ndarray:
            return a.astype(np.float32).astype(np.float64)

        lines = [(f32(s), f32(q)) for s, q in lines]
        circles = [(f32(c), r, f32(q)) for c, r, q in circles]
    want = pc.estimate(image_size=fr.image_size, lines=lines, circles=circles)
    got = pc.estimate(
        image_size=fr.image_size,
        lines=[(lay(s), lay(q)) for s, q in lines],
        circles=[(lay(c), r, lay(q)) for c, r, q in circles],
    )
    np.testing.assert_array_equal(got.K, want.K)
    np.testing.assert_array_equal(got.R, want.R)
    np.testing.assert_array_equal(got.t, want.t)
    np.testing.assert_array_equal(got.dist, want.dist)
