"""Issue 18's floor on the reported uncertainty: on simulated broadcast frames at 1 px noise
(``simulate_pitch_frames``: the generator's lens, the principal point drawn from its prior),
solved from lines and circles with ``estimate``'s defaults, f lies within 2 reported std of
the truth in 93-97 % of the frames."""

from __future__ import annotations

import math

import numpy as np
import planecam as pc


def test_f_is_covered_by_two_std_on_500_simulated_pitch_frames() -> None:
    inside = total = 0
    z = []
    for o in pc.simulate_pitch_frames(0, 700):
        truth = o.truth
        assert truth is not None
        kw = o.estimate_kwargs()
        if kw.get("off_plane") is None:
            kw.pop("off_plane")
        if sum(np.shape(seg) == (2, 2) for seg, _ in kw["lines"]) < 4:
            continue
        try:
            e = pc.estimate(**kw)
        except (pc.DegenerateError, pc.NoRealSolutionError):
            continue
        std = e.std["f"]
        if not math.isfinite(std):
            continue
        total += 1
        z.append((e.f - truth.K[0, 0]) / std)
        inside += abs(z[-1]) <= 2
        if total == 500:
            break
    assert total == 500
    # Measured: 93.6 % (468 of 500); the normalised errors (f - f_true) / std have std 1.05.
    assert 0.93 <= inside / total <= 0.97, inside / total
    assert 0.9 <= float(np.std(z)) <= 1.15, np.std(z)
