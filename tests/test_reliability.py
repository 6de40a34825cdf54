"""Hostile input: every option validated with a planecam exception naming it, arrays refused by
dtype, mask and dimensions (no PanicException), ranges with clear errors, Ctrl-C honoured in
long loops, and a command line that never prints a traceback."""

from __future__ import annotations

import _thread
import json
import subprocess
import sys
import threading
import time

import numpy as np
import planecam as pc
import pytest
from conftest import project, rodrigues
from planecam import experiment

PP = (255.5, 255.5)
K = np.array([[1000.0, 0, PP[0]], [0, 800.0, PP[1]], [0, 0, 1]])
OBJ = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [0.3, 0.2], [-0.4, 0.5]], dtype=float)
IMG = project(K, rodrigues([0.3, 0.4, 0.1]), np.array([0.1, -0.2, 6.0]), np.c_[OBJ, np.zeros(6)])


def solve(**kw):
    return pc.solve_p4p(OBJ, IMG, principal_point=PP, **kw)


def est(**kw):
    return pc.estimate(OBJ, IMG, principal_point=PP, **kw)


def pose(**kw):
    return pc.estimate_pose(OBJ, IMG, K, **kw)


def batch(**kw):
    return pc.solve_p4p_batch(OBJ, IMG[None], PP, **kw)


def sim(**kw):
    return pc.simulate(**kw)


def robust(**kw):
    return pc.estimate_robust(OBJ, IMG, principal_point=PP, **kw)


def calib(**kw):
    from planecam import _planecam

    return _planecam._calibrate([OBJ] * 3, [IMG] * 3, (512, 512), **kw)


def exp(**kw):
    return experiment.run(**{"trials": 2, "noise_levels": [0.1], **kw})


# (call, keyword arguments, the option named, the error is about the Python type)
BAD_OPTIONS = [
    (solve, {"degeneracy_tol": None}, "degeneracy_tol", True),
    (solve, {"degeneracy_tol": "1e-6"}, "degeneracy_tol", True),
    (solve, {"degeneracy_tol": 1 + 0j}, "degeneracy_tol", True),
    (solve, {"degeneracy_tol": True}, "degeneracy_tol", True),
    (solve, {"degeneracy_tol": 1.5}, "degeneracy_tol", False),
    (solve, {"degeneracy_tol": -1e-9}, "degeneracy_tol", False),
    (solve, {"planarity_tol": float("inf")}, "planarity_tol", False),
    (solve, {"planarity_tol": 10**400}, "planarity_tol", False),
    (est, {"max_iterations": -1}, "max_iterations", False),
    (est, {"max_iterations": 10**12}, "max_iterations", False),
    (est, {"max_iterations": 10**400}, "max_iterations", False),
    (est, {"max_iterations": 5.0}, "max_iterations", True),
    (est, {"refine": 1}, "refine", True),
    (est, {"refine": "yes"}, "refine", True),
    (est, {"refine": None}, "refine", True),
    (est, {"fix_alpha": 1e300}, "fix_alpha", False),
    (est, {"fix_alpha": 0.0}, "fix_alpha", False),
    (est, {"fix_alpha": "1"}, "fix_alpha", True),
    (est, {"sigma": -0.5}, "sigma", False),
    (est, {"sigma": 1e300}, "sigma", False),
    (est, {"sigma": np.array([0.5, 0.5])}, "sigma", True),
    (est, {"degeneracy_tol": 2.0}, "degeneracy_tol", False),
    (pose, {"max_iterations": -1}, "max_iterations", False),
    (pose, {"refine": 0}, "refine", True),
    (pose, {"planarity_tol": None}, "planarity_tol", True),
    (batch, {"degeneracy_tol": None}, "degeneracy_tol", True),
    (batch, {"planarity_tol": 2.0}, "planarity_tol", False),
    (sim, {"noise_level": 10**400}, "noise_level", False),
    (sim, {"noise_level": float("nan")}, "noise_level", False),
    (sim, {"noise_level": None}, "noise_level", True),
    (sim, {"noise": 3}, "noise", True),
    (sim, {"seed": 2.5}, "seed", True),
    (sim, {"seed": 2**64}, "seed", False),
    (sim, {"trial": True}, "trial", True),
    (sim, {"points": 10**30}, "points", False),
    (robust, {"threshold": None}, "threshold", True),
    (robust, {"confidence": "0.99"}, "confidence", True),
    (robust, {"max_iterations": 10**12}, "max_iterations", False),
    (robust, {"max_iterations": 2.5}, "max_iterations", True),
    (robust, {"local_optimization": 1}, "local_optimization", True),
    (robust, {"f_range": (1j, 2)}, "f_range", True),
    (robust, {"alpha_range": "ab"}, "alpha_range", True),
    (robust, {"refine_iterations": -1}, "refine_iterations", False),
    (robust, {"min_inliers": 4.0}, "min_inliers", True),
    (est, {"principal_point_sigma": "1"}, "principal_point_sigma", True),
    (est, {"distortion_sigma": (1j, 1)}, "distortion_sigma", True),
    (calib, {"model": 3}, "model", True),
    (calib, {"reject_outliers": "no"}, "reject_outliers", True),
    (calib, {"outlier_threshold": None}, "outlier_threshold", True),
    (calib, {"max_iterations": -2}, "max_iterations", False),
    (calib, {"degeneracy_tol": 3.0}, "degeneracy_tol", False),
    (exp, {"method": b"linear"}, "method", True),
    (exp, {"noise": "pink"}, "noise", False),
    (exp, {"noise_levels": [0.1, 1e7]}, "noise_levels", False),
    (exp, {"noise_levels": [0.1, "a"]}, "noise_levels", False),
    (exp, {"progress": 3}, "progress", True),
    (exp, {"trials": 10**9}, "trials", False),
    (exp, {"trials": "5"}, "trials", True),
]


@pytest.mark.parametrize("call, kwargs, option, wrong_type", BAD_OPTIONS)
def test_every_bad_option_raises_a_planecam_error_naming_it(call, kwargs, option, wrong_type):
    with pytest.raises(pc.InvalidInputError) as e:
        call(**kwargs)
    assert e.value.argument == option
    assert str(e.value).startswith(option)
    assert isinstance(e.value, ValueError)
    assert isinstance(e.value, TypeError) == wrong_type
    assert isinstance(e.value, pc.InvalidTypeError) == wrong_type


def test_good_option_types_are_accepted():
    assert est(refine=np.bool_(False), max_iterations=np.int32(5)).start == "linear"
    assert est(fix_alpha=np.float32(0.8), sigma=1).alpha == pytest.approx(0.8, rel=1e-7)
    assert solve(degeneracy_tol=0, planarity_tol=1).f == pytest.approx(1000, rel=1e-9)


def nested(depth: int) -> object:
    value: object = 0.0
    for _ in range(depth):
        value = [value]
    return value


@pytest.mark.parametrize(
    "bad, match, wrong_type",
    [
        (OBJ + 0j, "holds complex numbers", True),
        (np.ma.masked_array(OBJ, mask=np.eye(6, 2, dtype=bool)), "is a masked array", True),
        (OBJ.astype(object), "array of numbers", True),
        ([[0, 0], [1, None], [1, 1], [0, 1]], "holds Python objects", True),
        (OBJ.astype(str), "holds strings", True),
        (OBJ > 0, "holds booleans", True),
        ([[10**400, 0]] * 4, "holds Python objects", True),
        (np.zeros((1,) * 33), r"got shape \(1, 1, 1,", False),
        (np.zeros((1,) * 64), r"got shape \(1, 1, 1,", False),
        (nested(33), r"got shape \(1, 1, 1,", False),
        (np.zeros((6, 2), dtype=[("a", float), ("b", float)]), "does not hold numbers", True),
    ],
)
def test_unusable_arrays_are_refused_for_every_array_argument(bad, match, wrong_type):
    calls = {
        "object_points": lambda a: pc.solve_p4p(a, IMG, principal_point=PP),
        "image_points": lambda a: pc.estimate(OBJ, a, principal_point=PP),
    }
    for argument, call in calls.items():
        with pytest.raises(pc.InvalidInputError, match=match) as e:
            call(bad)
        assert e.value.argument == argument
        assert isinstance(e.value, TypeError) == wrong_type
    with pytest.raises(pc.InvalidInputError, match=match):
        pc.estimate_pose(OBJ, IMG, bad)
    with pytest.raises(pc.InvalidInputError, match=match):
        pc.solve_p4p_batch(OBJ, IMG[None], bad)
    with pytest.raises(pc.InvalidInputError, match=match):
        pc.homography(OBJ, bad)


def test_masked_arrays_and_complex_pairs_are_refused_not_coerced():
    with pytest.raises(pc.InvalidTypeError, match="principal_point must be an array of numbers"):
        pc.solve_p4p(OBJ, IMG, principal_point=(255.5 + 1j, 255.5))
    with pytest.raises(pc.InvalidTypeError, match="image_size"):
        pc.solve_p4p(OBJ, IMG, image_size=np.ma.masked_array([512, 512]))


@pytest.mark.parametrize("scale, match", [(1e45, "beyond the supported range"), (1e-150, "span")])
def test_object_units_beyond_the_range_give_a_range_error_not_a_wrong_reason(scale, match):
    for call in (
        lambda o: pc.solve_p4p(o, IMG, principal_point=PP),
        lambda o: pc.estimate(o, IMG, principal_point=PP),
        lambda o: pc.estimate_pose(o, IMG, K),
    ):
        with pytest.raises(pc.InvalidInputError, match=match) as e:
            call(OBJ * scale)
        assert e.value.argument == "object_points"
    # Inside the documented range the answer is exact, whatever the unit (f does not change).
    for scale in (1e-90, 1e-30, 1e25):
        assert pc.solve_p4p(OBJ * scale, IMG, principal_point=PP).f == pytest.approx(1000, 1e-8)
    r = pc.solve_p4p_batch(OBJ * 1e45, IMG[None], PP)
    assert r.status.tolist() == [pc.Status.INVALID_INPUT]


def test_a_hundred_thousand_collinear_points_are_refused_as_collinear():
    # The check is O(N) (repeated points: a hash grid; collinearity: the principal axes);
    # benchmarks/degenerate_input.py measures it (about 0.05 s).
    n = 100_000
    line = np.c_[np.linspace(0, 1, n), np.linspace(0, 2, n)]
    pixels = np.c_[np.linspace(0, 100, n), np.linspace(3, 7, n) ** 2]
    with pytest.raises(pc.DegenerateError, match="collinear") as e:
        pc.solve_p4p(line, pixels, principal_point=PP)
    assert e.value.reason == "collinear_points"
    with pytest.raises(pc.DegenerateError) as e:
        pc.solve_p4p(np.zeros((n, 2)), pixels, principal_point=PP)
    assert e.value.reason == "repeated_points" and "[0] and object_points[1]" in str(e.value)


def interrupt_after(seconds: float) -> threading.Timer:
    timer = threading.Timer(seconds, _thread.interrupt_main)
    timer.start()
    return timer


def test_ctrl_c_stops_the_experiment_promptly():
    # 10^7 trials of about 2 us: some 20 s uninterrupted.
    start = time.monotonic()
    timer = interrupt_after(0.3)
    try:
        with pytest.raises(KeyboardInterrupt):
            experiment.run(trials=10_000_000, noise_levels=[0.5])
    finally:
        timer.cancel()
    assert time.monotonic() - start < 10.0


def test_ctrl_c_stops_a_batch():
    rng = np.random.default_rng(0)
    obj = rng.uniform(-1, 1, (1000, 2))
    img = rng.uniform(0, 500, (4000, 1000, 2))  # 4000 DLTs of 1000 points, about 0.1 s
    timer = interrupt_after(0.01)
    try:
        with pytest.raises(KeyboardInterrupt):
            pc.solve_p4p_batch(obj, img, PP)
    finally:
        timer.cancel()


def test_a_failing_progress_callback_stops_the_experiment_with_its_error():
    def boom(done: int, total: int) -> None:
        raise RuntimeError(f"stop at {done}/{total}")

    with pytest.raises(RuntimeError, match="stop at 1/2000000"):
        experiment.run(trials=1_000_000, noise_levels=[0.0, 0.5], progress=boom)


def test_the_progress_bar_waits_then_counts_trials():
    import io

    out = io.StringIO()
    bar = experiment.ProgressBar(out, width=10, delay=3600)
    bar(5, 10)
    assert out.getvalue() == ""
    bar = experiment.ProgressBar(out, width=10, delay=0)
    bar(5, 10)
    assert out.getvalue() == "\r  [#####-----] 5/10 trials"


# ---------------------------------------------------------------------------------------------
# The command line: hostile files give one line on stderr and exit code 2, never a traceback.


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "planecam.cli", *args], capture_output=True, text=True, timeout=60
    )


VIEW = {
    "object_points": OBJ.tolist(),
    "image_points": IMG.tolist(),
    "principal_point": list(PP),
}


def with_(**changes: object) -> bytes:
    return json.dumps({**VIEW, **changes}).encode()


@pytest.mark.parametrize(
    "content, suffix, message",
    [
        ('{"a": "caf\xe9"}'.encode("latin-1"), ".json", "is not UTF-8 text (byte 0xe9"),
        (json.dumps(VIEW).encode("utf-16"), ".json", "is UTF-16 text; save it as UTF-8"),
        (bytes(range(256)) * 4, ".json", "is a binary file"),
        (b"[" * 100_000 + b"]" * 100_000, ".json", "JSON nested too deeply"),
        (with_(image_size="64"), ".json", "'image_size' must be a pair of numbers"),
        (with_(principal_point=[True, 2]), ".json", "'principal_point'[0] must be a number"),
        (with_(object_points="[[0, 0]]"), ".json", "'object_points' must be a list of points"),
        (with_(image_points=[[1, 2, 3]] * 6), ".json", "'image_points'[0] must be a point"),
        (with_(object_points=[[1e308 * 10, 0]] * 6), ".json", "object_points[0] is infinite"),
        (
            b'{"object_points": [[1' + b"0" * 400 + b', 0]], "image_points": []}',
            ".json",
            "too large for a float",
        ),
        (
            b'{"object_points": [[1' + b"0" * 5000 + b', 0]], "image_points": []}',
            ".json",
            "not usable JSON",
        ),
        (json.dumps({"object_points": [], "views": {"a": [1, 2]}}).encode(), ".json", "view 'a'"),
        (json.dumps({"object_points": [], "views": [1]}).encode(), ".json", "'views' must be"),
        (b"x,y,u,v\n" + b"1" * 200_000 + b",0,0,0\n", ".csv", "not a usable CSV file"),
        (b"x,y,u,v\n0,0,\xff,1\n", ".csv", "is not UTF-8 text"),
        (b" " * (17 * 1024 * 1024), ".json", "larger than 16 MiB"),
    ],
)
def test_hostile_files_give_one_line_and_exit_code_2(tmp_path, content, suffix, message):
    path = tmp_path / f"in{suffix}"
    path.write_bytes(content)
    r = cli("solve", str(path), "--principal-point", "255.5", "255.5")
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1
    assert message in r.stderr, r.stderr


def test_utf8_with_a_byte_order_mark_is_read(tmp_path):
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + json.dumps(VIEW).encode())
    r = cli("solve", str(path), "--json", "--linear")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["f"] == pytest.approx(1000, rel=1e-9)
    csv = tmp_path / "bom.csv"
    rows = "\n".join(",".join(map(str, [*o, *i])) for o, i in zip(OBJ, IMG))
    csv.write_bytes(b"\xef\xbb\xbfx,y,u,v\n" + rows.encode())
    r = cli("solve", str(csv), "--principal-point", "255.5", "255.5", "--linear")
    assert r.returncode == 0, r.stderr


def test_devices_directories_and_bad_numbers_on_the_command_line(tmp_path):
    for args in (
        ["solve", "/dev/zero"],
        ["solve", str(tmp_path)],
        ["solve", str(tmp_path / "none.json")],
    ):
        r = cli(*args)
        assert r.returncode == 2 and "Traceback" not in r.stderr, (args, r.stderr)
        assert r.stderr.count("\n") == 1
    path = tmp_path / "v.json"
    path.write_bytes(json.dumps(VIEW).encode())
    for extra, code in (
        (["--fix-alpha", "1e300"], 2),
        (["--degeneracy-tol", "2"], 2),
        (["--sigma", "nan"], 2),
        (["--principal-point", "1e400", "0"], 2),
    ):
        r = cli("solve", str(path), *extra)
        assert r.returncode == code and "Traceback" not in r.stderr, (extra, r.stderr)
    r = cli("experiment", "--trials", "1000000000", "--out", str(tmp_path))
    assert r.returncode == 2 and "trials must be at most 10000000" in r.stderr


@pytest.mark.parametrize("function", ["solve_p4p", "estimate", "homography"])
def test_long_calls_release_the_gil(function):
    # While a call on 200 000 points runs in a thread (5 to 100 ms), this thread keeps running
    # Python: it could not, inside the call, if the call held the GIL (the margin covers the
    # interpreter's switch interval around the call, shortened to 0.1 ms here).
    from conftest import random_scene

    sc = random_scene(np.random.default_rng(1), 200_000)
    img = sc.img + np.random.default_rng(2).normal(0, 0.5, sc.img.shape)
    fn = getattr(pc, function)
    args = (sc.obj, img) if function == "homography" else (sc.obj, img, sc.pp)
    calls: list[tuple[float, float]] = []
    done = threading.Event()

    def work() -> None:
        for _ in range(3):
            start = time.perf_counter()
            fn(*args)
            calls.append((start, time.perf_counter()))
        done.set()

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-4)
    try:
        worker = threading.Thread(target=work)
        worker.start()
        ticks: list[float] = []
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.0002)
        worker.join()
    finally:
        sys.setswitchinterval(interval)
    margin = 1e-3
    inside = [t for t in ticks for a, b in calls if a + margin < t < b - margin]
    assert inside, (calls, len(ticks))


def test_the_new_classes_fit_the_hierarchy_and_pickle():
    import pickle

    assert issubclass(pc.InvalidTypeError, pc.InvalidInputError)
    assert issubclass(pc.InvalidTypeError, TypeError)
    assert issubclass(pc.InternalError, pc.PlanecamError)
    with pytest.raises(pc.InvalidTypeError) as e:
        solve(degeneracy_tol=None)
    again = pickle.loads(pickle.dumps(e.value))
    assert type(again) is pc.InvalidTypeError and again.argument == "degeneracy_tol"
    assert str(again) == str(e.value)


def test_ctrl_c_stops_a_refinement_of_very_many_points():
    # 10^6 noisy points: each refinement step is a pass over all of them, the whole estimate
    # about a second or more; Ctrl-C is honoured between steps.
    rng = np.random.default_rng(1)
    obj = rng.uniform(-1, 1, (1_000_000, 2))
    R = np.array([[1, 0, 0], [0, np.cos(0.6), -np.sin(0.6)], [0, np.sin(0.6), np.cos(0.6)]])
    xc = np.c_[obj, np.zeros(len(obj))] @ R.T + [0.1, 0.2, 4.0]
    img = 800 * xc[:, :2] / xc[:, 2:] + PP + rng.normal(0, 0.5, (len(obj), 2))
    timer = interrupt_after(0.05)
    try:
        with pytest.raises(KeyboardInterrupt):
            pc.estimate(obj, img, image_size=(2 * PP[0] + 1, 2 * PP[1] + 1))
    finally:
        timer.cancel()


def test_ctrl_c_stops_a_calibration_of_very_many_views():
    # 5000 views of a 10 x 10 board: each refinement step is a pass over half a million
    # points; Ctrl-C is honoured between steps.
    rng = np.random.default_rng(3)
    g = np.stack(np.meshgrid(np.arange(10.0), np.arange(10.0)), -1).reshape(-1, 2) * 0.1
    views = []
    for _ in range(5000):
        a, b = rng.uniform(-0.5, 0.5, 2)
        ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
        R = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]]) @ np.array(
            [[1, 0, 0], [0, ca, -sa], [0, sa, ca]]
        )
        xc = np.c_[g - 0.45, np.zeros(len(g))] @ R.T + [0, 0, rng.uniform(2, 4)]
        img = 800 * xc[:, :2] / xc[:, 2:] + PP + rng.normal(0, 0.3, (len(g), 2))
        views.append((g, img))
    timer = interrupt_after(0.05)
    try:
        with pytest.raises(KeyboardInterrupt):
            pc.calibrate(views, (2 * PP[0] + 1, 2 * PP[1] + 1))
    finally:
        timer.cancel()


def test_ctrl_c_stops_the_robust_sampling():
    # Pure outliers and a sample limit of 10^7: seconds of sampling without Ctrl-C.
    rng = np.random.default_rng(2)
    obj = rng.uniform(-1, 1, (2000, 2))
    img = rng.uniform(0, 511, (2000, 2))
    timer = interrupt_after(0.05)
    try:
        with pytest.raises(KeyboardInterrupt):
            pc.estimate_robust(obj, img, principal_point=PP, max_iterations=10_000_000)
    finally:
        timer.cancel()
