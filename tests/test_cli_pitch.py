"""``planecam pitch``: reading annotation folders, writing SoccerNet cameras, the CSV and the
overlays; solving frames from their lines and circles, and frames with too little listed as
failed (issue 18)."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import planecam as pc
import pytest
from planecam.cli import main
from planecam.cli.pitch import run_frames, write_overlay
from planecam.pitch import (
    FrameSolution,
    PitchObservations,
    jac,
    read_soccernet_camera,
    soccer_pitch,
    solve_frame,
)


@pytest.fixture(scope="module")
def frames() -> list[PitchObservations]:
    return pc.simulate_pitch_frames(11, 6, image_size=(960, 540), distortion=False)


def write_folder(folder: Path, frames: list[PitchObservations]) -> list[Path]:
    folder.mkdir(exist_ok=True)
    paths = []
    for i, o in enumerate(frames):
        p = folder / f"{i:05d}.json"
        p.write_text(json.dumps(o.to_soccernet()))
        paths.append(p)
    return paths


def truth_solver(frames: list[PitchObservations]) -> object:
    """A stand-in for solve_frame: the true camera of the frame with the same lines."""

    def solve(obs: PitchObservations) -> FrameSolution:
        for o in frames:
            same = o.names == obs.names and all(
                np.allclose(a[2], b[2], atol=1e-6) for a, b in zip(o.lines, obs.lines)
            )
            if same:
                assert o.truth is not None
                return FrameSolution(o.truth, 1.5, None)
        raise pc.InvalidInputError("unknown frame")

    return solve


def test_a_frame_with_too_little_fails_clearly_and_the_others_solve(
    tmp_path: Path,
    frames: list[PitchObservations],
    capsys: pytest.CaptureFixture[str],
) -> None:
    """A frame with two plane lines only: solve_frame raises the core's typed error saying
    what is missing; in a folder run it is listed as failed and the others solve."""
    o = frames[0]
    plane = tuple(ln for ln in o.lines if ln[1].shape == (2, 2))[:2]
    thin = PitchObservations(lines=plane, circles=(), image_size=o.image_size)
    with pytest.raises(pc.InvalidInputError, match=r"2 line\(s\) on the plane.*add 2 more"):
        solve_frame(thin)
    write_folder(tmp_path / "ann", [frames[1], thin, frames[2]])
    code = main(["pitch", str(tmp_path / "ann"), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 0  # bad frames are listed, not fatal
    assert "1 of 3 frames failed" in err and err.count("add 2 more") == 1
    rows = list(csv.DictReader(open(tmp_path / "out" / "cameras.csv")))
    assert [r["frame"] for r in rows] == ["00000", "00001", "00002"]
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert "add 2 more" in rows[1]["error"]


def test_writer_paths(tmp_path: Path, frames: list[PitchObservations]) -> None:
    files = write_folder(tmp_path / "ann", frames)
    bad = tmp_path / "ann" / "00099.json"
    bad.write_text(json.dumps({"Middle line": [{"x": 0.5, "y": 0.5}]}))
    (tmp_path / "ann" / "00100.json").write_text(json.dumps({"Stand roof": []}))
    out, stdout, stderr = tmp_path / "out", io.StringIO(), io.StringIO()
    code = run_frames(
        sorted((tmp_path / "ann").glob("*.json")),
        (960, 540),
        soccer_pitch(),
        out,
        None,
        solver=truth_solver(frames),  # type: ignore[arg-type]
        stdout=stdout,
        stderr=stderr,
    )
    assert code == 0
    err = stderr.getvalue()
    assert "2 of 8 frames failed" in err and "00099.json: InvalidInputError" in err
    assert "'Middle line' has 1 point(s)" in err and "Stand roof" in err
    assert stdout.getvalue().count("f = ") == len(files)
    rows = {r["frame"]: r for r in csv.DictReader(open(out / "cameras.csv"))}
    assert len(rows) == 8 and rows["00099"]["status"] == "failed"
    for i, o in enumerate(frames):
        tr = o.truth
        assert tr is not None
        cam = json.loads((out / f"camera_{i:05d}.json").read_text())
        K, R, t, d = read_soccernet_camera(cam, (960, 540))
        np.testing.assert_allclose(K, tr.K, atol=1e-9)
        np.testing.assert_allclose(t, tr.t, atol=1e-9)
        # What the official evaluator would score on this output: the truth's JaC.
        ann = json.loads(files[i].read_text())
        assert jac(ann, K, R, t, d, (960, 540), 5).value == jac(o, tr.K, tr.R, tr.t).value
        assert float(rows[f"{i:05d}"]["f"]) == pytest.approx(tr.K[0, 0], rel=1e-5)
        assert rows[f"{i:05d}"]["f_std"] == "1.5"
    assert not (out / "camera_00099.json").exists()


def test_overlay(tmp_path: Path, frames: list[PitchObservations]) -> None:
    cv2 = pytest.importorskip("cv2")
    o = frames[0]
    assert o.truth is not None
    image = np.zeros((540, 960, 3), np.uint8)
    cv2.imwrite(str(tmp_path / "00000.png"), image)
    write_overlay(tmp_path / "00000.png", o.truth, soccer_pitch(), tmp_path / "o.png")
    drawn = cv2.imread(str(tmp_path / "o.png"))
    assert drawn.shape == image.shape
    # The template is drawn where the annotated lines are.
    for _, _, px in o.lines:
        for u, v in np.round(px[:2]).astype(int):
            patch = drawn[max(v - 3, 0) : v + 4, max(u - 3, 0) : u + 4]
            assert patch.any()
    assert 0.005 < (drawn.sum(axis=2) > 0).mean() < 0.2
    # Through the command's writer, with images found by stem.
    write_folder(tmp_path / "ann", frames[:1])
    run_frames(
        [tmp_path / "ann" / "00000.json"],
        (960, 540),
        soccer_pitch(),
        tmp_path / "out",
        tmp_path,
        solver=truth_solver(frames),  # type: ignore[arg-type]
        stdout=io.StringIO(),
        stderr=io.StringIO(),
    )
    assert (tmp_path / "out" / "overlay_00000.png").is_file()


def test_bad_input_exit_codes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "empty").mkdir()
    assert main(["pitch", str(tmp_path / "empty")]) == 2
    assert "no *.json" in capsys.readouterr().err
    assert main(["pitch", str(tmp_path / "missing.json")]) == 2
    assert main(["pitch", str(tmp_path / "empty"), "--template", "curling"]) == 2
    assert "--template must be one of soccer, basketball, tennis" in capsys.readouterr().err
    f = tmp_path / "a.json"
    f.write_text("{}")
    assert main(["pitch", str(f), "--image-size", "960.5", "540"]) == 2
    assert main(["pitch", str(f), "--images", str(tmp_path)]) == 2
    assert "give --out DIR too" in capsys.readouterr().err


def test_custom_template_file(tmp_path: Path) -> None:
    from planecam.cli.pitch import load_template

    tpl = tmp_path / "court.json"
    tpl.write_text(json.dumps(pc.pitch.tennis_court().to_dict()))
    assert load_template(str(tpl)).to_dict() == pc.pitch.tennis_court().to_dict()
    assert load_template("basketball").name.startswith("basketball")


def test_solve_simulated_frames(tmp_path: Path, frames: list[PitchObservations]) -> None:
    good = 0
    for o in frames:
        tr = o.truth
        assert tr is not None
        s = solve_frame(o)
        good += jac(o, s.camera.K, s.camera.R, s.camera.t, s.camera.dist, o.image_size).value > 0.9
    assert good >= len(frames) - 1
    write_folder(tmp_path / "ann", frames)
    assert main(["pitch", str(tmp_path / "ann"), "--out", str(tmp_path / "out")]) == 0
    assert len(list((tmp_path / "out").glob("camera_*.json"))) == len(frames)


def test_images_without_opencv_names_the_extra(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(__import__("sys").modules, "cv2", None)  # import cv2 -> ImportError
    f = tmp_path / "a.json"
    f.write_text("{}")
    code = main(["pitch", str(f), "--images", str(tmp_path), "--out", str(tmp_path / "o")])
    assert code == 2 and "pip install 'planecam[detect]'" in capsys.readouterr().err


def bad_folder(folder: Path, frames: list[PitchObservations]) -> list[Path]:
    """The frames' annotations with bad files in between: two lines only, a line with one
    point, not JSON, an unknown element (a warning), an empty annotation, a NaN coordinate."""
    paths = write_folder(folder, frames)
    ann = [json.loads(p.read_text()) for p in paths[:4]]
    first = next(iter(ann[1]))
    bad = {
        "b0_two_lines.json": json.dumps(dict(list(ann[0].items())[:2])),
        "b1_one_point.json": json.dumps({**ann[1], first: ann[1][first][:1]}),
        "b2_not_json.json": "{not json",
        "b3_unknown.json": json.dumps({**ann[2], "Stand roof": [{"x": 0.1, "y": 0.2}] * 2}),
        "b4_empty.json": "{}",
        "b5_nan.json": json.dumps({**ann[3], first: [{"x": float("nan"), "y": 0.5}] * 2}),
    }
    for name, text in bad.items():
        (folder / name).write_text(text)
        paths.append(folder / name)
    return sorted(paths)


@pytest.mark.parametrize("chunk", [1, 4, 512])
def test_batched_folder_output_is_the_frame_by_frame_output(
    tmp_path: Path, frames: list[PitchObservations], chunk: int
) -> None:
    """The default path (solve_frames over chunks, through estimate_batch) prints and writes
    exactly what solving each frame alone with solve_frame does, bad frames listed the same."""
    files = bad_folder(tmp_path / "ann", frames)
    outputs = {}
    for name, kwargs in [("batched", {"chunk": chunk}), ("single", {"solver": solve_frame})]:
        stdout, stderr = io.StringIO(), io.StringIO()
        code = run_frames(
            files, (960, 540), soccer_pitch(), tmp_path / name, None,
            stdout=stdout, stderr=stderr, **kwargs,  # type: ignore[arg-type]
        )  # fmt: skip
        written = {p.name: p.read_bytes() for p in sorted((tmp_path / name).iterdir())}
        outputs[name] = (code, stdout.getvalue(), stderr.getvalue(), written)
    assert outputs["batched"] == outputs["single"]
    code, out, err, written = outputs["batched"]
    assert code == 0 and out.count("f = ") == len(frames) + 1  # b3 solves, with a warning
    assert "5 of 12 frames failed" in err and "b3_unknown.json: skipped 1 element" in err
    for name in ("b0_two_lines", "b1_one_point", "b2_not_json", "b4_empty", "b5_nan"):
        assert f"  {name}.json: " in err
    assert "b4_empty.json: InvalidInputError: the frame has no usable element" in err
    assert len([n for n in written if n.startswith("camera_")]) == len(frames) + 1


def test_camera_json_is_json_dumps_with_indent(frames: list[PitchObservations]) -> None:
    from planecam.cli.pitch import camera_json

    for o in frames:
        tr = o.truth
        assert tr is not None
        js = pc.pitch.soccernet_camera(tr.K, tr.R, tr.t, tr.dist, tr.image_size)
        assert camera_json(js) == json.dumps(js, indent=4)
    odd = {"a": float("nan"), "b": [float("inf"), -float("inf"), -0.0, 1e-300], "c": []}
    assert camera_json(odd) == json.dumps(odd, indent=4)
    assert camera_json({}) == json.dumps({}, indent=4)
    other = {"n": 3, "s": "x", "l": [1, 2.0], "d": {"x": 1.0}}  # not floats: json.dumps
    assert camera_json(other) == json.dumps(other, indent=4)


def test_annotation_pixels_fast_path_equals_the_point_by_point_reading(
    frames: list[PitchObservations], monkeypatch: pytest.MonkeyPatch
) -> None:
    """read_soccernet_annotation reads a file's pixels in one go when it can; the result is
    the element-by-element reading's, bit for bit, and it declines whatever that reading would
    refuse (which then says what is wrong)."""
    import planecam.pitch._observations as module

    def known(name: str) -> bool:
        return name in soccer_pitch().segments or name.rstrip() in {
            k.rstrip() for k in soccer_pitch().segments
        }

    annotations = [o.to_soccernet() for o in frames]
    annotations[0]["Line unknown"] = [{"x": 2.0, "y": "?"}]  # ignored, never read
    annotations[1]["Stand roof"] = [{"x": 0.5, "y": 0.5}] * 2  # unknown: skipped
    annotations[2][next(iter(annotations[2]))] = [{"x": 0, "y": 1}, {"x": 1, "y": 0}]  # ints
    with pytest.warns(pc.pitch.PitchWarning, match="Stand roof"):
        fast = [module.read_soccernet_annotation(a) for a in annotations]
    with monkeypatch.context() as m, pytest.warns(pc.pitch.PitchWarning, match="Stand roof"):
        m.setattr(module, "_pixels_fast", lambda *args: None)
        slow = [module.read_soccernet_annotation(a) for a in annotations]
    for f, s in zip(fast, slow):
        assert f.names == s.names and f.skipped == s.skipped
        for a, b in zip(f.lines + f.circles, s.lines + s.circles):
            np.testing.assert_array_equal(a[-1], b[-1])
    assert module._pixels_fast(annotations[0], known, (960, 540)) is not None
    np.testing.assert_array_equal(fast[2].lines[0][2], [[0.0, 539.0], [959.0, 0.0]])
    good = annotations[3]
    name = next(iter(good))
    for declined in (
        [{"x": 0.1, "y": True}],
        [{"x": 0.1}],
        [{"x": 0.1, "y": 2.0}],
        [{"x": float("nan"), "y": 0.1}],
        [[0.1, 0.2]],
        [{"x": "0.1", "y": 0.2}],
        [{"x": 10**400, "y": 0.2}],
    ):
        bad = {**good, name: declined}
        assert module._pixels_fast(bad, known, (960, 540)) is None
        with pytest.raises(pc.InvalidInputError, match=f"element {name!r}"):
            module.read_soccernet_annotation(bad)
    assert module._pixels_fast({3: [], **good}, known, (960, 540)) is None
    # A tuple of points: declined by the fast path, read one by one.
    as_tuple = {**good, name: tuple(good[name])}
    assert module._pixels_fast(as_tuple, known, (960, 540)) is None
    np.testing.assert_array_equal(
        module.read_soccernet_annotation(as_tuple).lines[0][2],
        module.read_soccernet_annotation(good).lines[0][2],
    )
