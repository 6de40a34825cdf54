"""Shared helpers: seeded synthetic scenes built with numpy alone (independent of the Rust
scene generator), and the real chessboard data."""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"
EXAMPLES = Path(__file__).parent.parent / "examples"

NO_CHROMIUM = (
    "no Chromium found (apt-get install chromium, or set PLANECAM_CHROMIUM); "
    "scripts/test.sh installs it"
)


def chromium() -> str | None:
    """The browser of the Playwright tests of `planecam ui`: $PLANECAM_CHROMIUM, else the
    first of chromium, chromium-browser, google-chrome on the PATH."""
    env = os.environ.get("PLANECAM_CHROMIUM")
    if env:
        return env
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


REFERENCE = {"left": (962.9, 962.5, 322.2, 270.9), "right": (968.2, 966.5, 337.3, 245.2)}


def rodrigues(rvec: np.ndarray) -> np.ndarray:
    rvec = np.asarray(rvec, dtype=float)
    theta = np.linalg.norm(rvec)
    if theta < 1e-12:
        return np.eye(3)
    k = rvec / theta
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(theta) * kx + (1 - np.cos(theta)) * kx @ kx


def rotation_angle(a: np.ndarray, b: np.ndarray) -> float:
    d = a.T @ b
    w = np.array([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]])
    return float(np.arctan2(0.5 * np.linalg.norm(w), 0.5 * (np.trace(d) - 1)))


@dataclass
class Scene:
    f: float
    alpha: float
    pp: tuple[float, float]
    R: np.ndarray
    t: np.ndarray
    obj: np.ndarray  # (N, 2)
    img: np.ndarray  # (N, 2)

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.f, 0, self.pp[0]], [0, self.alpha * self.f, self.pp[1]], [0, 0, 1]])

    def kappa(self) -> float:
        n = self.R[:, 2]
        return float(2 * abs(n[0] * n[1] * n[2]) / ((1 - n[0] ** 2) * (1 - n[1] ** 2)))


def project(K: np.ndarray, R: np.ndarray, t: np.ndarray, X: np.ndarray) -> np.ndarray:
    xc = X @ R.T + t
    uv = xc @ K.T
    return uv[:, :2] / uv[:, 2:]


def spread_quality(p: np.ndarray) -> float:
    c = p - p.mean(axis=0)
    if len(p) == 4:
        r2 = (c**2).sum(axis=1).mean()
        areas = []
        for omit in range(4):
            a, b, d = (p[i] for i in range(4) if i != omit)
            areas.append(abs((b - a)[0] * (d - a)[1] - (b - a)[1] * (d - a)[0]))
        return float(min(areas) / r2)
    ev = np.linalg.eigvalsh(c.T @ c)
    return float(np.sqrt(max(ev[0], 0) / ev[1]))


def random_scene(
    rng: np.random.Generator,
    n: int = 4,
    f: float | None = None,
    alpha: float | None = None,
    pp: tuple[float, float] | None = None,
    tilt: tuple[float, float] = (0.15, 1.3),
) -> Scene:
    """A well-posed random view of n points in [-1, 1]^2 (kappa > 1e-3, points not nearly
    collinear in the plane or the image)."""
    while True:
        ff = f if f is not None else float(np.exp(rng.uniform(np.log(100), np.log(10000))))
        aa = alpha if alpha is not None else float(rng.uniform(0.3, 3.0))
        c = (
            pp
            if pp is not None
            else (float(rng.uniform(-2000, 3000)), float(rng.uniform(-2000, 3000)))
        )
        theta = rng.uniform(*tilt)
        phi = rng.uniform(0, 2 * np.pi)
        R = rodrigues(theta * np.array([np.cos(phi), np.sin(phi), 0])) @ rodrigues(
            [0, 0, rng.uniform(0, 2 * np.pi)]
        )
        depth = rng.uniform(3, 8)
        t = np.array([rng.uniform(-0.3, 0.3) * depth, rng.uniform(-0.3, 0.3) * depth, depth])
        obj = rng.uniform(-1, 1, size=(n, 2))
        X = np.c_[obj, np.zeros(n)]
        if np.any((X @ R.T + t)[:, 2] <= 0):
            continue
        K = np.array([[ff, 0, c[0]], [0, aa * ff, c[1]], [0, 0, 1]])
        img = project(K, R, t, X)
        s = Scene(ff, aa, c, R, t, obj, img)
        if s.kappa() > 1e-3 and spread_quality(obj) > 0.1 and spread_quality(img) > 0.1:
            return s


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def corners() -> dict:
    return json.loads((DATA / "corners.json").read_text())


def pytest_terminal_summary(terminalreporter) -> None:  # type: ignore[no-untyped-def]
    """The fuzzing harness's counts (tests/test_fuzz.py), when it ran."""
    import sys

    fuzz = sys.modules.get("test_fuzz")
    outcomes = getattr(fuzz, "OUTCOMES", None)
    if not outcomes:
        return
    tr = terminalreporter
    tr.section("planecam fuzzing harness")
    total = sum(outcomes.values())
    tr.write_line(f"{total} calls, {fuzz.EXAMPLES} examples per test; outcomes:")
    for (name, cls), n in sorted(outcomes.items()):
        tr.write_line(f"  {name:24s} {cls:22s} {n}")
