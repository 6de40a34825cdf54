"""The paper's experiment (section 5): exactness, reproducibility, the file formats, the
command, the scene generator exposed as ``planecam.simulate``, and bad arguments."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import planecam as pc
import pytest
from conftest import project
from planecam import experiment
from planecam.cli import main

LEVEL_INTS = ["trials", "solved", "no_real_solution", "degenerate"]
LEVEL_FLOATS = [
    "noise",
    "f_mean",
    "f_median",
    "alpha_mean",
    "alpha_median",
    "r1_dot_mean",
    "r2_dot_mean",
    "r3_dot_mean",
    "t_rel_error_mean",
]


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    """The default command (seed 0, 200 trials, 21 levels), run once for the module."""
    out = tmp_path_factory.mktemp("default")
    assert main(["experiment", "--out", str(out)]) == 0
    return out


def test_zero_noise_is_exact():
    (lv,) = experiment.run(noise_levels=[0.0])["levels"]
    assert lv["trials"] == lv["solved"] == 200
    assert lv["no_real_solution"] == lv["degenerate"] == 0
    for key in ("f_mean", "f_median"):
        assert abs(lv[key] - 1000.0) <= 1e-9 * 1000.0, lv[key]
    for key in ("alpha_mean", "alpha_median"):
        assert abs(lv[key] - 0.8) <= 1e-9, lv[key]
    for i in (1, 2, 3):
        assert abs(lv[f"r{i}_dot_mean"] - 1.0) <= 1e-12
    assert lv["t_rel_error_mean"] < 1e-9


def test_json_has_the_specified_levels_keys_and_types(default_run):
    out = json.loads((default_run / "experiment.json").read_text())
    cfg = out["config"]
    assert cfg["f"] == 1000 and cfg["alpha"] == 0.8 and cfg["image_size"] == [512, 512]
    assert cfg["trials"] == 200 and cfg["seed"] == 0 and cfg["points_per_trial"] == 4
    assert cfg["noise_levels"] == [i / 20 for i in range(21)]
    assert cfg["noise_levels"][:4] == [0.0, 0.05, 0.1, 0.15]
    assert [lv["noise"] for lv in out["levels"]] == cfg["noise_levels"]
    for lv in out["levels"]:
        for k in LEVEL_INTS:
            assert type(lv[k]) is int, k
        for k in LEVEL_FLOATS:
            assert type(lv[k]) is float, k
        assert lv["trials"] == 200
        assert lv["solved"] + lv["no_real_solution"] + lv["degenerate"] == lv["trials"]


def test_csv_has_one_row_per_level_and_the_figure_is_a_png(default_run):
    rows = (default_run / "experiment.csv").read_text().splitlines()
    assert len(rows) == 22
    header = rows[0].split(",")
    assert set(LEVEL_INTS + LEVEL_FLOATS) <= set(header)
    levels = json.loads((default_run / "experiment.json").read_text())["levels"]
    assert float(rows[11].split(",")[header.index("f_median")]) == levels[10]["f_median"]
    png = (default_run / "experiment.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_the_same_seed_gives_identical_files_and_another_seed_other_numbers(tmp_path):
    args = ["experiment", "--trials", "20"]
    for name, seed in (("a", "3"), ("b", "3"), ("c", "4")):
        assert main([*args, "--seed", seed, "--out", str(tmp_path / name)]) == 0
    a, b, c = ((tmp_path / n / "experiment.json").read_text() for n in "abc")
    assert a == b
    assert (tmp_path / "a" / "experiment.csv").read_bytes() == (
        tmp_path / "b" / "experiment.csv"
    ).read_bytes()
    la, lc = json.loads(a)["levels"], json.loads(c)["levels"]
    assert la[10]["f_mean"] != lc[10]["f_mean"]
    assert la[20]["t_rel_error_mean"] != lc[20]["t_rel_error_mean"]


def test_errors_grow_with_the_noise():
    lo, hi = experiment.run(noise_levels=[0.05, 1.0], seed=1)["levels"]
    assert hi["f_rel_error_median"] > 3 * lo["f_rel_error_median"]
    assert hi["t_rel_error_median"] > 3 * lo["t_rel_error_median"]
    assert hi["alpha_abs_error_median"] > 3 * lo["alpha_abs_error_median"]
    for i in (1, 2, 3):
        assert hi[f"r{i}_dot_mean"] < lo[f"r{i}_dot_mean"]
    assert hi["no_real_solution"] > lo["no_real_solution"]


def test_command_prints_a_table_and_the_paths(default_run, capsys, tmp_path):
    assert main(["experiment", "--trials", "5", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].startswith("planecam experiment: 5 trials per level, 4 points")
    assert lines[1].split()[:4] == ["noise", "solved", "no", "real"]
    assert lines[2].split()[:2] == ["0.00", "5"]
    assert len(lines) == 2 + 21 + 1 and lines[-1].startswith("wrote ")
    assert str(tmp_path / "experiment.png") in lines[-1]


def test_simulate_is_the_experiments_trial():
    s = pc.simulate(seed=2, trial=7, noise_level=0.5)
    assert s["object_points"].shape == s["image_points"].shape == (4, 2)
    assert s["f"] == 1000.0 and s["alpha"] == 0.8 and s["principal_point"] == (255.5, 255.5)
    R, t = s["R"], s["t"]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    K = np.array([[1000.0, 0, 255.5], [0, 800.0, 255.5], [0, 0, 1]])
    X = np.c_[s["object_points"], np.zeros(4)]
    np.testing.assert_allclose(project(K, R, t, X), s["image_points_exact"], atol=1e-9)
    assert np.all((X @ R.T + t)[:, 2] > 0) and (-(R.T @ t))[2] > 0  # in front, front side
    exact = s["image_points_exact"]
    assert np.all((exact >= -0.5) & (exact <= 511.5))
    d = s["image_points"] - exact
    assert np.all(np.abs(d) <= 0.5) and np.any(d != 0)
    # The same scene at every level; the noise pattern scales with the level.
    z = pc.simulate(seed=2, trial=7)
    np.testing.assert_array_equal(z["image_points"], exact)
    one = pc.simulate(seed=2, trial=7, noise_level=1.0)
    np.testing.assert_allclose(one["image_points"] - exact, 2 * d, atol=1e-12)
    # The experiment solves exactly these inputs: a one-trial run is trial 0.
    (lv,) = experiment.run(trials=1, seed=2, noise_levels=[0.5])["levels"]
    first = pc.simulate(seed=2, trial=0, noise_level=0.5)
    sol = pc.solve_p4p(first["object_points"], first["image_points"], image_size=(512, 512))
    assert lv["f_mean"] == sol.f and lv["alpha_median"] == sol.alpha
    # (the dot product is summed in another order by numpy: equal to rounding)
    assert lv["r1_dot_mean"] == pytest.approx(float(sol.R[:, 0] @ first["R"][:, 0]), rel=1e-14)


def test_more_points_and_gaussian_noise():
    s = pc.simulate(seed=0, trial=1, points=12, noise="gaussian", noise_level=0.3)
    assert s["object_points"].shape == (12, 2)
    r = experiment.run(trials=40, points=12, noise="gaussian", noise_levels=[0.0, 0.5])
    assert r["config"]["points_per_trial"] == 12 and r["config"]["noise"] == "gaussian"
    assert abs(r["levels"][0]["f_mean"] / 1000 - 1) < 1e-9
    four = experiment.run(trials=40, noise="gaussian", noise_levels=[0.5])["levels"][0]
    assert r["levels"][1]["f_rel_error_median"] < four["f_rel_error_median"]


def test_the_refined_method_answers_where_the_linear_solver_cannot():
    lin = experiment.run(trials=100, noise_levels=[0.0, 1.0])
    ref = experiment.run(trials=100, noise_levels=[0.0, 1.0], method="refined")
    assert ref["config"]["method"] == "refined"
    assert abs(ref["levels"][0]["f_mean"] / 1000 - 1) < 1e-9
    assert lin["levels"][1]["no_real_solution"] > 0 and ref["levels"][1]["no_real_solution"] == 0
    assert ref["levels"][1]["solved"] == 100
    # With 20 points both are close to the Cramér-Rao bound (the 8-parameter camera and the
    # 8-dof homography correspond one to one): the refined estimate is not worse.
    lin20 = experiment.run(trials=60, points=20, noise_levels=[1.0])["levels"][0]
    ref20 = experiment.run(trials=60, points=20, noise_levels=[1.0], method="refined")["levels"][0]
    assert ref20["f_rel_error_median"] < 1.1 * lin20["f_rel_error_median"]
    assert ref20["solved"] == 60


def test_progress_counts_trials_after_each_level_and_a_failing_callback_stops_the_run():
    calls: list[tuple[int, int]] = []
    experiment.run(
        trials=2, noise_levels=[0.0, 0.5, 1.0], progress=lambda d, n: calls.append((d, n))
    )
    # The first trial, then at most every 50 ms, and after each level: (trials done, in all).
    assert calls[0] == (1, 6) and calls[-1] == (6, 6)
    assert {(2, 6), (4, 6), (6, 6)} <= set(calls)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)

    def boom(done: int, total: int) -> None:
        raise KeyError("stop")

    with pytest.raises(KeyError):
        experiment.run(trials=2, noise_levels=[0.0, 0.5], progress=boom)


@pytest.mark.parametrize(
    "kwargs, argument, message",
    [
        ({"trials": 0}, "trials", "trials must be at least 1; got 0"),
        ({"trials": -3}, "trials", "trials must be a whole number >= 1; got -3"),
        ({"points": 3}, "points", "points must be between 4"),
        ({"points": 101}, "points", "points must be between 4"),
        ({"noise_levels": [0.1, -0.5]}, "noise_levels", "noise_levels[1] is -0.5"),
        ({"noise_levels": [float("nan")]}, "noise_levels", "noise_levels[0] is NaN"),
        ({"noise_levels": "abc"}, "noise_levels", "must be a sequence of numbers"),
        ({"noise": "laplace"}, "noise", "noise must be 'uniform' or 'gaussian'"),
        ({"method": "ml"}, "method", "method must be one of 'linear', 'refined'"),
        ({"seed": -1}, "seed", "seed must be a whole number in [0, 2**64)"),
    ],
)
def test_bad_arguments_raise_invalid_input_naming_them(kwargs, argument, message):
    with pytest.raises(pc.InvalidInputError) as e:
        experiment.run(**kwargs)
    assert e.value.argument == argument
    assert message in str(e.value)
    assert isinstance(e.value, ValueError)


def test_simulate_rejects_bad_arguments():
    with pytest.raises(pc.InvalidInputError, match="noise_level must be finite") as e:
        pc.simulate(noise_level=-1.0)
    assert e.value.argument == "noise_level"
    with pytest.raises(pc.InvalidInputError, match="too large for a float") as e:
        pc.simulate(noise_level=10**400)
    assert e.value.argument == "noise_level" and isinstance(e.value, ValueError)
    with pytest.raises(pc.InvalidTypeError, match="noise must be a string") as e:
        pc.simulate(noise=3)
    assert isinstance(e.value, TypeError)
    with pytest.raises(pc.InvalidInputError, match="trial must be a whole number >= 0") as e:
        pc.simulate(trial=-1)
    assert e.value.argument == "trial"


@pytest.mark.parametrize(
    "args, message",
    [
        (["--trials", "0"], "trials must be at least 1"),
        (["--points", "3"], "points must be between 4"),
        (["--noise", "pink"], "noise must be 'uniform' or 'gaussian'"),
    ],
)
def test_command_errors_are_one_line_with_exit_code_2(tmp_path, args, message):
    r = subprocess.run(
        [sys.executable, "-m", "planecam.cli", "experiment", *args, "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and r.stdout == ""
    assert message in r.stderr and r.stderr.count("\n") == 1
    assert not (tmp_path / "experiment.json").exists()


def test_docs_table_and_figure_are_those_of_the_default_run(default_run):
    root = Path(__file__).parent.parent
    section = (root / "docs" / "experiment.md").read_text()
    rows = [r.split("|")[1:-1] for r in section.splitlines() if re.match(r"\| \d\.\d\d \|", r)]
    levels = json.loads((default_run / "experiment.json").read_text())["levels"]
    assert len(rows) == len(levels) == 21
    for row, lv in zip(rows, levels):
        cells = [c.strip() for c in row]
        assert cells[:3] == [f"{lv['noise']:.2f}", str(lv["solved"]), str(lv["no_real_solution"])]
        assert cells[4] == f"{lv['f_median']:.2f}" and cells[7] == f"{lv['alpha_median']:.4f}"
    assert "](experiment.png)" in section
    assert (root / "docs" / "experiment.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
