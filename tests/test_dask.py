"""planecam.dask: the per-frame cameras on a local Dask cluster (2 worker processes) equal the
serial reference bit for bit; bad frames are failed rows; the Parquet layout is checked and
round-trips."""

from __future__ import annotations

import math
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

REASON = "planecam.dask needs the [dask] extra (dask[dataframe], distributed, pyarrow)"
pytest.importorskip("dask.dataframe", reason=REASON)
pytest.importorskip("distributed", reason=REASON)
pytest.importorskip("pyarrow", reason=REASON)

import dask.dataframe as dd  # noqa: E402
import pandas as pd  # noqa: E402
import planecam as pc  # noqa: E402
import planecam.dask as pcd  # noqa: E402
from distributed import Client, LocalCluster  # noqa: E402
from planecam.dask import _frames  # noqa: E402

N_MATCHES, FRAMES_PER_MATCH = 4, 500
GOOD = ["sim-000", "sim-001", "sim-002", "sim-003"]


def point_rows(match: str, frame: int, xy: Any, uv: Any, names: Any = None) -> pd.DataFrame:
    xy, uv = np.asarray(xy, dtype=float), np.asarray(uv, dtype=float)
    n = len(xy)
    nan = np.full(n, np.nan)
    return pd.DataFrame(
        {
            "match": [match] * n,
            "frame": np.full(n, frame, dtype=np.int64),
            "element": [f"P{i}" for i in range(n)] if names is None else list(names),
            "kind": ["point"] * n,
            "x": xy[:, 0],
            "y": xy[:, 1],
            "x2": nan,
            "y2": nan,
            "z": nan,
            "z2": nan,
            "radius": nan,
            "u": uv[:, 0],
            "v": uv[:, 1],
            "image_width": np.full(n, 1280, dtype=np.int64),
            "image_height": np.full(n, 720, dtype=np.int64),
        }
    )


def bad_frames(good: pd.DataFrame) -> pd.DataFrame:
    """Match "bad": frame 0 a NaN pixel, 1 three points, 2 points and a line (solved: the core
    takes lines), 3 an unknown kind, 4 two image sizes, 5 a good frame (a copy of sim-000's
    frame 0)."""
    f0 = good[(good["match"] == "sim-000") & (good["frame"] == 0)]
    xy, uv = f0[["x", "y"]].to_numpy(), f0[["u", "v"]].to_numpy()
    nan_uv = uv.copy()
    nan_uv[1, 0] = np.nan
    line = point_rows("bad", 2, xy, uv)
    line.loc[0:1, "kind"] = "line"
    line.loc[0:1, "element"] = "Side line top"
    line.loc[0:1, ["x", "y", "x2", "y2"]] = [-52.5, -34.0, 52.5, -34.0]
    kind = point_rows("bad", 3, xy, uv)
    kind.loc[0, "kind"] = "ellipse"
    size = point_rows("bad", 4, xy, uv)
    size.loc[0, "image_width"] = 1920
    parts = [
        point_rows("bad", 0, xy, nan_uv),
        point_rows("bad", 1, xy[:3], uv[:3]),
        line,
        kind,
        size,
        point_rows("bad", 5, xy, uv, f0["element"]),
    ]
    return pd.concat(parts, ignore_index=True)


@pytest.fixture(scope="module")
def observations() -> pd.DataFrame:
    good = pcd.simulate_observations(N_MATCHES, FRAMES_PER_MATCH, seed=0)
    return pd.concat([good, bad_frames(good)], ignore_index=True)


@pytest.fixture(scope="module")
def serial(observations: pd.DataFrame) -> pd.DataFrame:
    return pcd.estimate_frames_serial(observations)


@pytest.fixture(scope="module")
def dataset(observations: pd.DataFrame, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("observations")
    pcd.write_observations(observations, path)
    return path


@pytest.fixture(scope="module")
def client() -> Iterator[Client]:
    cluster = LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    )
    c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def by_frame(df: pd.DataFrame) -> pd.DataFrame:
    return df.sort_values(["match", "frame"]).reset_index(drop=True)


# --------------------------------------------------------------------------------------------
# The serial reference


def test_serial_table(observations: pd.DataFrame, serial: pd.DataFrame) -> None:
    assert list(serial.columns) == list(pcd.RESULT_COLUMNS)
    assert len(serial) == N_MATCHES * FRAMES_PER_MATCH + 6
    assert serial.equals(by_frame(serial))
    ok = serial[serial["match"] != "bad"]
    assert (ok["status"] == "ok").all()
    assert ok["converged"].all() and (ok["iterations"] > 0).all()
    # Against the single call on the same frame, and the broadcast generator's truth.
    frames = pc.simulate_broadcast(2, 8)  # the first 8 frames of match sim-002
    row = ok[(ok["match"] == "sim-002") & (ok["frame"] == 7)].iloc[0]
    fr = frames[7]
    # The rows in their canonical order (by element for points): the same numbers exactly.
    order = np.argsort(np.array(fr.names), kind="stable")
    e = pc.estimate(fr.object_points[order], fr.image_points[order], image_size=fr.image_size)
    # In the generator's order, only the last digits differ (the solve sums in another order).
    e0 = pc.estimate(fr.object_points, fr.image_points, image_size=fr.image_size)
    assert e0.f != e.f and abs(e0.f - e.f) < 1e-9 * e.f
    assert row["f"] == e.f and row["reprojection_error"] == e.reprojection_error
    assert [row["rx"], row["ry"], row["rz"]] == list(e.rvec)
    assert [row["k1"], row["k2"], row["p1"], row["p2"], row["k3"]] == list(e.dist)
    centre = [row["cx_m"], row["cy_m"], row["cz_m"]]
    np.testing.assert_allclose(centre, fr.centre, atol=5.0)
    assert row["f_std"] == e.std["f"] and abs(row["f"] - fr.f) < 4 * row["f_std"]


def test_row_order_does_not_matter(observations: pd.DataFrame, serial: pd.DataFrame) -> None:
    some = observations[observations["match"].isin(["bad", "sim-001"])]
    shuffled = some.sample(frac=1.0, random_state=1).reset_index(drop=True)
    want = serial[serial["match"].isin(["bad", "sim-001"])].reset_index(drop=True)
    pd.testing.assert_frame_equal(pcd.estimate_frames_serial(shuffled), want, check_exact=True)


def test_bad_frames_are_failed_rows(serial: pd.DataFrame) -> None:
    bad = serial[serial["match"] == "bad"].set_index("frame")
    assert list(bad.index) == [0, 1, 2, 3, 4, 5]
    failed_frames = [0, 1, 3, 4]
    assert list(bad["status"]) == ["InvalidInputError"] * 2 + ["ok"] + ["InvalidInputError"] * 2 + [
        "ok"
    ]
    assert "image_points" in bad.loc[0, "message"] or "finite" in bad.loc[0, "message"]
    assert "4" in bad.loc[1, "message"]
    assert math.isfinite(bad.loc[2, "f"])  # points and a line: the line enters the solve
    assert "'ellipse'" in bad.loc[3, "message"]
    assert "image_width" in bad.loc[4, "message"]
    failed = bad.loc[failed_frames]
    assert failed[list(pcd.RESULT_COLUMNS[4:-2])].isna().all().all()
    assert failed["iterations"].isna().all() and failed["converged"].isna().all()
    good = serial[(serial["match"] == "sim-000") & (serial["frame"] == 0)].iloc[0]
    assert bad.loc[5, "f"] == good["f"]


def test_empty_observations_give_an_empty_table(observations: pd.DataFrame) -> None:
    empty = pcd.estimate_frames_serial(observations.head(0))
    pd.testing.assert_frame_equal(empty, pcd.result_meta())


def test_estimate_options_reach_estimate(observations: pd.DataFrame) -> None:
    few = observations[observations["match"] == "sim-001"]
    few = few[few["frame"] < 20]
    fixed = pcd.estimate_frames_serial(few, alpha=1.0, distortion="none")
    assert (fixed["alpha"] == 1.0).all() and (fixed["k1"] == 0.0).all()
    with pytest.raises(pc.InvalidInputError, match="no option 'alhpa'") as err:
        pcd.estimate_frames_serial(few, alhpa=1.0)
    assert err.value.argument == "alhpa"
    with pytest.raises(pc.InvalidInputError, match="from the observations") as err:
        pcd.estimate_frames_serial(few, image_size=(640, 480))
    assert err.value.argument == "image_size"


# --------------------------------------------------------------------------------------------
# Observations to the arguments of estimate


def test_frames_to_observations_points(observations: pd.DataFrame) -> None:
    part = observations[observations["match"] == "sim-003"].iloc[::-1]
    obs = pcd.frames_to_observations(part)
    assert [(m, f) for m, f, _ in obs] == [("sim-003", k) for k in range(FRAMES_PER_MATCH)]
    fr = pc.simulate_broadcast(3, 1)[0]
    match, frame, kwargs = obs[0]
    assert set(kwargs) == {"object_points", "image_points", "image_size"}
    assert kwargs["image_size"] == (1280, 720)
    order = np.argsort(np.array(fr.names), kind="stable")  # the canonical order: by element
    np.testing.assert_array_equal(kwargs["object_points"], fr.object_points[order])
    np.testing.assert_array_equal(kwargs["image_points"], fr.image_points[order])
    with pytest.raises(pc.InvalidInputError, match="match 'bad' frame 3: unknown kind"):
        pcd.frames_to_observations(observations[observations["match"] == "bad"])


def test_planned_arguments_when_estimate_has_them(monkeypatch: pytest.MonkeyPatch) -> None:
    """Lines, circles and points off the plane become the planned arguments of issue 18 once
    estimate's signature has them."""
    planned = frozenset(["object_points", "image_points", "image_size", "lines", "circles"])
    monkeypatch.setattr(_frames, "estimate_parameters", lambda: planned | {"off_plane"})
    rows = point_rows("m", 3, [[0, 0], [1, 0], [0, 1]], [[10, 10], [20, 10], [10, 20]])
    rows.loc[2, ["kind", "element", "z"]] = ["off_plane", "L_GOAL_TL_POST", -2.44]
    line = point_rows("m", 3, [[0, 0]] * 3, [[5, 1], [6, 2], [7, 3]])
    line[["kind", "element", "x", "y", "x2", "y2"]] = ["line", "Middle line", 0.0, -34.0, 0.0, 34.0]
    circle = point_rows("m", 3, [[0, 0]] * 3, [[1, 1], [2, 3], [4, 1]])
    circle[["kind", "element", "radius"]] = ["circle", "Circle central", 9.15]
    [(_, _, kw)] = pcd.frames_to_observations(pd.concat([rows, line, circle]))
    np.testing.assert_array_equal(kw["object_points"], [[0, 0], [1, 0]])
    [(segment, pixels)] = kw["lines"]
    np.testing.assert_array_equal(segment, [[0, -34], [0, 34]])
    np.testing.assert_array_equal(pixels, [[5, 1], [6, 2], [7, 3]])
    [(centre, radius, pixels)] = kw["circles"]
    assert list(centre) == [0, 0] and radius == 9.15 and len(pixels) == 3
    X, pixels = kw["off_plane"]
    np.testing.assert_array_equal(X, [[0, 1, -2.44]])
    np.testing.assert_array_equal(pixels, [[10, 20]])
    # A line whose rows disagree on the segment names the element; off_plane still missing.
    line.loc[1, "x2"] = 1.0
    with pytest.raises(pc.InvalidInputError, match="'Middle line'.*same segment"):
        pcd.frames_to_observations(line)
    monkeypatch.setattr(_frames, "estimate_parameters", lambda: planned)
    with pytest.raises(pc.InvalidInputError, match="off_plane observations need") as err:
        pcd.frames_to_observations(rows)
    assert err.value.argument == "off_plane"


# --------------------------------------------------------------------------------------------
# The layout and the Parquet round trip


@pytest.mark.parametrize(
    ("column", "change"),
    [
        ("v", "drop"),
        ("image_height", "drop"),
        ("frame", "float"),
        ("u", "str"),
        ("x", "float32"),
        ("kind", "int"),
        ("image_width", "float"),
    ],
)
def test_layout_is_checked(observations: pd.DataFrame, column: str, change: str) -> None:
    df = observations.head(50).copy()
    if change == "drop":
        df = df.drop(columns=column)
    elif change == "str":
        df[column] = df[column].astype(str)
    elif change == "int":
        df[column] = 1
    else:
        df[column] = df[column].astype(change)
    for run in (
        lambda: pcd.estimate_frames_serial(df),
        lambda: pcd.estimate_frames(dd.from_pandas(df, npartitions=2)),  # before any task
        lambda: pcd.frames_to_observations(df),
        lambda: pcd.write_observations(df, "never-written"),
    ):
        with pytest.raises(pc.InvalidInputError, match=f"'{column}'") as err:
            run()
        assert err.value.argument == column
    assert not Path("never-written").exists()


def test_parquet_round_trip(observations: pd.DataFrame, dataset: Path) -> None:
    files = sorted(dataset.glob("part-*.parquet"))
    assert len(files) == N_MATCHES + 1  # one file per match
    ddf = pcd.read_observations(dataset)
    assert ddf.npartitions == N_MATCHES + 1
    assert list(ddf.divisions) == ["bad", *GOOD, GOOD[-1]]
    assert pcd.partitioned_by_match(ddf) and pcd.by_match(ddf) is ddf  # no shuffle
    back = ddf.compute().reset_index()
    want = observations.sort_values(["match", "frame"], kind="stable").reset_index(drop=True)
    assert list(back.columns) == list(pcd.COLUMNS)
    for c in pcd.COLUMNS:
        a, b = back[c].to_numpy(), want[c].to_numpy()
        if c in ("match", "element", "kind"):
            assert list(a) == list(b), c
        else:
            assert a.dtype == b.dtype, c
            np.testing.assert_array_equal(a.view(np.uint8), b.view(np.uint8), err_msg=c)
    with pytest.raises(pc.InvalidInputError, match="already holds a dataset"):
        pcd.write_observations(observations, dataset)


def test_parquet_through_an_fsspec_url(observations: pd.DataFrame) -> None:
    """Any fsspec URL (here an in-memory filesystem, so one process: the sync scheduler)."""
    import dask

    few = observations[observations["frame"] < 3]
    files = pcd.write_observations(few, "memory://planecam-test/obs")
    assert len(files) == N_MATCHES + 1 and files[0].endswith("obs/part-000000.parquet")
    ddf = pcd.read_observations("memory://planecam-test/obs")
    assert pcd.partitioned_by_match(ddf)
    with dask.config.set(scheduler="sync"):
        out = pcd.estimate_frames(ddf).compute()
    pd.testing.assert_frame_equal(by_frame(out), pcd.estimate_frames_serial(few), check_exact=True)


# --------------------------------------------------------------------------------------------
# On the local cluster


def test_dask_equals_serial_from_parquet(client: Client, dataset: Path, serial: pd.DataFrame):
    ddf = pcd.estimate_frames(pcd.read_observations(dataset))
    assert ddf.npartitions == N_MATCHES + 1
    out = client.compute(ddf).result()
    pd.testing.assert_frame_equal(by_frame(out), serial, check_exact=True)


def test_dask_equals_serial_after_shuffle(
    client: Client, observations: pd.DataFrame, serial: pd.DataFrame
) -> None:
    """Rows in random order, split into partitions anywhere (frames across partitions): the
    shuffle on match puts every frame back together."""
    shuffled = observations.sample(frac=1.0, random_state=2).reset_index(drop=True)
    ddf = dd.from_pandas(shuffled, npartitions=3, sort=False)
    assert not pcd.partitioned_by_match(ddf)
    out = pcd.estimate_frames(ddf).compute()
    pd.testing.assert_frame_equal(by_frame(out), serial, check_exact=True)
    assert (out["status"] != "ok").sum() == 4 and not math.isnan(out["f"].max())


def test_import_planecam_does_not_import_dask() -> None:
    """The core package never needs the extra; planecam.dask imports Dask only when it runs."""
    code = (
        "import sys, planecam; a = [m for m in ('pandas', 'dask') if m in sys.modules]; "
        "import planecam.dask; print(a, [m for m in ('dask', 'distributed') if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[] []"


# --------------------------------------------------------------------------------------------
# Per-shot cameras: split_shots and calibrate_sequence per match


@pytest.fixture(scope="module")
def shot_observations() -> tuple[pd.DataFrame, Any, Any]:
    """Match "cut": 60 frames, a cut to a second camera after frame 39; match "one": 40
    frames of one camera; match "bad": a NaN pixel in frame 1 of an otherwise good shot."""
    cut = pc.simulate_shot(2, 60, cut_after=39)
    one = pc.simulate_shot(3, 40)
    bad_frames = one.kwargs()[:30]
    lines = list(bad_frames[1]["lines"])
    seg, px = lines[0]
    px = np.array(px, dtype=float)
    px[0, 0] = np.nan
    bad_frames[1] = dict(bad_frames[1], lines=[(seg, px), *lines[1:]])
    df = pd.concat(
        [
            pcd.observations_of_frames("cut", cut.kwargs(), (1280, 720)),
            pcd.observations_of_frames("one", one.kwargs(), (1280, 720)),
            pcd.observations_of_frames("bad", bad_frames, (1280, 720)),
        ],
        ignore_index=True,
    )
    return df, cut, one


@pytest.fixture(scope="module")
def shots_serial(shot_observations: tuple[pd.DataFrame, Any, Any]) -> pd.DataFrame:
    return pcd.calibrate_shots_serial(shot_observations[0])


def test_shots_serial_table(
    shot_observations: tuple[pd.DataFrame, Any, Any], shots_serial: pd.DataFrame
) -> None:
    _, cut, one = shot_observations
    out = shots_serial
    assert list(out.columns) == list(pcd.SHOT_RESULT_COLUMNS)
    assert out.equals(by_frame(out)) and len(out) == 60 + 40 + 30
    c = out[out["match"] == "cut"]
    # The cut splits the match into two shots at the true frame; each camera's centre shared.
    assert (c["shot"].to_numpy() == (np.arange(60) >= 40)).all()
    for shot, truth in ((0, cut.centre[0]), (1, cut.centre[-1])):
        rows = c[(c["shot"] == shot) & (c["status"] == "ok")]
        centres = rows[["cx_m", "cy_m", "cz_m"]].to_numpy()
        assert np.allclose(centres, centres[0], atol=1e-9)  # one centre per shot
        assert np.linalg.norm(centres[0] - truth) < 0.5
    # The same frames through calibrate_sequence directly: the same camera (the rows come in
    # the layout's canonical order, another order of the same sums: equal to rounding and the
    # refinement's stopping tolerance, which leaves a step below 0.01 of the std untaken).
    r = pc.calibrate_sequence(one.kwargs(), (1280, 720))
    o = out[out["match"] == "one"]
    assert (o["shot"] == 0).all() and (o["status"] == "ok").all()
    f = o["f"].to_numpy()
    assert np.all(np.abs(f - r.f) <= 0.01 * r.std["f"])
    assert np.allclose(o["f_std"], r.std["f"], rtol=1e-3)
    # A bad frame is a failed row naming its match and frame; its shot is solved without it.
    b = out[out["match"] == "bad"]
    assert b["status"].iloc[1] == "InvalidInputError"
    assert "match 'bad' frame 1" in b["message"].iloc[1] and "NaN" in b["message"].iloc[1]
    assert math.isnan(b["f"].iloc[1]) and (b["status"].drop(b.index[1]) == "ok").all()


def test_shot_options_are_checked(shot_observations: tuple[pd.DataFrame, Any, Any]) -> None:
    df = shot_observations[0]
    with pytest.raises(pc.InvalidInputError, match="no option 'threshold'") as e:
        pcd.calibrate_shots_serial(df, threshold=3.0)
    assert e.value.argument == "threshold"
    with pytest.raises(pc.InvalidInputError, match="min_frames"):
        pcd.calibrate_shots(dd.from_pandas(df, npartitions=1), min_frames=0)


def test_shots_on_dask_equal_serial(
    client: Client, shot_observations: tuple[pd.DataFrame, Any, Any], shots_serial: pd.DataFrame
) -> None:
    """On the 2-worker local cluster, rows shuffled across partitions: the same table."""
    df = shot_observations[0].sample(frac=1.0, random_state=1).reset_index(drop=True)
    ddf = dd.from_pandas(df, npartitions=3, sort=False)
    out = client.compute(pcd.calibrate_shots(ddf)).result()
    pd.testing.assert_frame_equal(by_frame(out), shots_serial, check_exact=True)
