"""The planecam command: output, JSON, input formats, error lines and exit codes."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import EXAMPLES
from planecam.cli import main


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "planecam.cli", *args], capture_output=True, text=True
    )


def test_solve_prints_a_summary_of_the_shipped_example():
    p = run("solve", str(EXAMPLES / "left13.json"))
    assert p.returncode == 0, p.stderr
    assert "30 points" in p.stdout and "f " in p.stdout and "alpha (fy/fx)" in p.stdout
    # Only the image size is in the file: the principal point and alpha (square pixels) are
    # under priors.
    assert "principal point   (" in p.stdout and "estimated under a prior" in p.stdout
    assert "alpha (fy/fx)     0.99" in p.stdout
    assert "distortion        k1 = " in p.stdout


def test_json_output_is_machine_readable_and_matches_the_api(capsys, corners):
    import planecam as pc

    v = corners["views"]["left13.jpg"]
    args = (corners["object_points"], v["image_points"])
    assert main(["solve", str(EXAMPLES / "left13.json"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    e = pc.estimate(*args, image_size=v["image_size"])
    assert out["f"] == e.f and out["alpha"] == e.alpha and out["n_points"] == 30
    np.testing.assert_array_equal(out["R"], e.R)
    assert out["std"] == e.std and out["iterations"] == e.iterations
    # Square pixels by default (image size only): eq. (10) with alpha = 1 starts.
    assert out["start"] == "fixed_alpha" and out["modes"]["alpha"] == "prior"
    assert set(out) >= {"fx", "fy", "K", "rvec", "t", "reprojection_error", "covariance"}
    assert out["dist"] == e.dist.tolist() and out["modes"] == e.modes
    assert out["modes"]["cx"] == "prior" and out["pixel_sigma"] == e.pixel_sigma
    # --linear: the paper's solver alone.
    assert main(["solve", str(EXAMPLES / "left13.json"), "--json", "--linear"]) == 0
    lin = json.loads(capsys.readouterr().out)
    s = pc.solve_p4p(*args, image_size=v["image_size"])
    assert lin["f"] == s.f and lin["conditioning"] == s.conditioning and "H" in lin
    assert "std" not in lin


def test_summary_shows_uncertainty_and_warnings(capsys):
    assert main(["solve", str(EXAMPLES / "left13.json")]) == 0
    text = capsys.readouterr().out
    assert "maximum likelihood" in text and " ± " in text and "std rotation" in text
    assert main(["solve", str(EXAMPLES / "left13_4pts.json")]) == 0
    text = capsys.readouterr().out
    assert "± ?" in text and "warning: 4 points leave no degrees of freedom" in text
    assert main(["solve", str(EXAMPLES / "left13_4pts.json"), "--sigma", "0.5"]) == 0
    assert "± ?" not in capsys.readouterr().out
    assert main(["solve", str(EXAMPLES / "left13.json"), "--fix-alpha", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["alpha"] == 1.0 and out["std"]["alpha"] == 0.0 and out["start"] == "fixed_alpha"
    assert main(["solve", str(EXAMPLES / "left13.json"), "--linear", "--sigma", "1"]) == 2


def test_csv_and_principal_point_override(capsys):
    assert (
        main(["solve", str(EXAMPLES / "right13.csv"), "--image-size", "640", "480", "--json"]) == 0
    )
    a = json.loads(capsys.readouterr().out)
    assert (
        main(
            [
                "solve",
                str(EXAMPLES / "right13.csv"),
                "--principal-point",
                "337.3",
                "245.2",
                "--json",
            ]
        )
        == 0
    )
    b = json.loads(capsys.readouterr().out)
    # The image centre is the prior's mean; with square pixels one plane view moves it within
    # the prior's sigma (24 px), here towards the reference calibration's (337.3, 245.2).
    ref, centre = np.array([337.3, 245.2]), np.array([319.5, 239.5])
    moved = np.array(a["principal_point"])
    assert np.linalg.norm(moved - centre) < 24
    assert np.linalg.norm(moved - ref) < np.linalg.norm(centre - ref)
    assert b["principal_point"] == [337.3, 245.2]
    assert a["f"] != b["f"]


def test_multi_view_json_needs_a_view(tmp_path, capsys, corners):
    p = tmp_path / "corners.json"
    p.write_text(json.dumps(corners))
    assert main(["solve", str(p)]) == 2
    assert "choose one with --view" in capsys.readouterr().err
    assert main(["solve", str(p), "--view", "right13.jpg", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["n_points"] == 30


def test_3d_csv_without_header(tmp_path, capsys):
    rows = np.loadtxt(EXAMPLES / "right13.csv", delimiter=",", skiprows=1)
    p = tmp_path / "pts.csv"
    np.savetxt(p, np.c_[rows[:, :2], np.full(len(rows), 2.0), rows[:, 2:]], delimiter=",")
    assert main(["solve", str(p), "--image-size", "640", "480", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "plane_origin" in out and out["plane_origin"][2] == pytest.approx(2.0)


@pytest.mark.parametrize(
    "content, suffix, code, message",
    [
        (
            '{"object_points": [[0, 0]], "image_points": [[1, 1]], "image_size": [640, 480]}',
            ".json",
            2,
            "at least 4 are needed",
        ),
        ("{not json", ".json", 2, "not valid JSON"),
        ('{"image_points": []}', ".json", 2, "missing 'object_points'"),
        ("x,y,u,v\n0,0,1,1\n1,0,2,x\n", ".csv", 2, "every row needs 4 numbers"),
        (
            '{"object_points": [[-1,-1],[1,-1],[1,1],[-1,1]], '
            '"image_points": [[100,100],[200,100],[200,200],[100,200]], '
            '"principal_point": [150, 150]}',
            ".json",
            3,
            "degenerate configuration (fronto_parallel)",
        ),
    ],
)
def test_errors_are_one_line_on_stderr_with_an_exit_code(tmp_path, content, suffix, code, message):
    p = tmp_path / f"in{suffix}"
    p.write_text(content)
    r = (
        run("solve", str(p), "--image-size", "640", "480")
        if suffix == ".csv"
        else run("solve", str(p))
    )
    assert r.returncode == code
    assert r.stdout == ""
    assert message in r.stderr and r.stderr.count("\n") == 1
    assert "Traceback" not in r.stderr


def test_missing_file_and_missing_principal_point(tmp_path):
    r = run("solve", str(tmp_path / "nope.json"))
    assert r.returncode == 2 and "no such file" in r.stderr
    r = run("solve", str(EXAMPLES / "right13.csv"))
    assert r.returncode == 2 and "--principal-point" in r.stderr and "--image-size" in r.stderr


def test_console_script_is_installed():
    import shutil

    exe = shutil.which("planecam")
    assert exe is not None
    r = subprocess.run([exe, "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.startswith("planecam ")


def test_principal_point_and_distortion_options(capsys):
    ex = str(EXAMPLES / "left13.json")
    assert main(["solve", ex, "--principal-point-sigma", "0", "--distortion", "none"]) == 0
    text = capsys.readouterr().out
    assert "principal point   (319.500 (fixed), 239.500 (fixed)) px, fixed" in text
    assert "k1, k2, p1, p2, k3 fixed at 0" in text
    lens = "0.03,0.5,0.006,-0.007,-1.4"
    assert main(["solve", ex, "--distortion", lens, "--principal-point", "322.2", "270.9"]) == 0
    text = capsys.readouterr().out
    assert "(given, fixed)" in text and "322.200 (fixed)" in text
    assert main(["solve", ex, "--distortion", "k2"]) == 2
    assert "distortion must be" in capsys.readouterr().err
    assert main(["solve", ex, "--distortion", "0.1,x"]) == 2
    assert main(["solve", ex, "--linear", "--distortion", "k1"]) == 2


def test_alpha_option_prior_free_or_fixed(capsys, corners):
    import planecam as pc

    v = corners["views"]["left13.jpg"]
    args = (corners["object_points"], v["image_points"])
    example = str(EXAMPLES / "left13.json")
    std = {}
    for flag, mode in (("prior", "prior"), ("free", "free"), ("1", "fixed")):
        assert main(["solve", example, "--json", "--alpha", flag]) == 0
        out = json.loads(capsys.readouterr().out)
        std[mode] = out["std"]["alpha"]
        alpha: str | float = 1.0 if flag == "1" else flag
        e = pc.estimate(*args, image_size=v["image_size"], alpha=alpha)
        assert out["modes"]["alpha"] == mode and out["f"] == e.f and out["alpha"] == e.alpha
    assert main(["solve", example, "--json", "--alpha-sigma", "0.05"]) == 0
    loose = json.loads(capsys.readouterr().out)
    assert std["fixed"] == 0 and std["prior"] < loose["std"]["alpha"] < std["free"], std
    assert main(["solve", example, "--alpha", "square"]) == 2
    assert "--alpha must be prior, free or a number" in capsys.readouterr().err
    assert main(["solve", example, "--alpha", "free", "--alpha-sigma", "0.01"]) == 2
    assert "alpha_sigma" in capsys.readouterr().err
