"""Scene.observe_trial: the tactile frames and the closed loop's matches as numpy arrays,
consistent with the trial's own result."""

from __future__ import annotations

import numpy as np
import pytest

import grasplab


@pytest.fixture(scope="module")
def observed(default_scene: grasplab.Scene) -> dict:
    return default_scene.observe_trial(1, loop="closed")


def test_the_result_is_run_trials(observed: dict, default_scene: grasplab.Scene) -> None:
    assert set(observed) == {"result", "tactile", "matches"}
    assert observed["result"] == default_scene.run_trial(1, loop="closed")


def test_tactile_frames_per_finger(observed: dict) -> None:
    t = observed["tactile"]
    rows, cols = t["rows"], t["cols"]
    assert (rows, cols) == (16, 16)
    n = len(t["time_s"])
    assert n > 10
    assert t["time_s"].dtype == np.float64 and t["step"].dtype == np.uint64
    assert np.all(np.diff(t["time_s"]) > 0)
    assert np.all(np.diff(t["step"].astype(np.int64)) > 0)
    # The pads sample at their frame rate: one sample per period.
    assert np.allclose(np.diff(t["time_s"]), t["frame_period_s"], rtol=0.05)
    assert len(t["phase"]) == n
    assert set(t["phase"]) <= {"approach", "squeeze", "settle", "disturb"}
    assert t["phase"][0] == "approach" and t["phase"][-1] == "disturb"
    assert len(t["fingers"]) == 3
    for f in t["fingers"]:
        assert f["pressure_pa"].shape == (n, rows, cols)
        assert f["pressure_pa"].dtype == np.float32
        assert f["ideal_pressure_pa"].shape == (n, rows, cols)
        assert f["ideal_pressure_pa"].dtype == np.float32
        assert f["touching"].shape == (n,) and f["touching"].dtype == np.bool_
        assert f["normal_force_n"].shape == (n,)
        assert f["pad_pose"].shape == (n, 3)
        assert np.all(f["ideal_pressure_pa"] >= 0)
        # Every finger touches by the squeeze and presses: pressure where it touches,
        # none where it does not (the ideal frame is noise-free).
        assert f["touching"].any()
        touching = f["touching"]
        assert np.all(f["ideal_pressure_pa"][~touching].max(axis=(1, 2)) == 0)
        assert f["ideal_pressure_pa"][touching].max() > 0
        # Σ p·A of the sensed frame is the pad's force reading.
        area = t["tactel_area_m2"]
        sums = f["pressure_pa"].astype(np.float64).sum(axis=(1, 2)) * area
        assert np.allclose(sums, f["total_force_n"], rtol=1e-4, atol=1e-6)


def test_matches_are_the_results_matched_steps(observed: dict) -> None:
    m = observed["matches"]
    steps = [
        (i, s)
        for i, f in enumerate(observed["result"]["positioning"])
        for s in f["steps"]
        if s["matched"] is not None
    ]
    k = len(m["finger"])
    assert k == len(steps) > 0
    # The matches ran finger by finger within each round; the result lists them per
    # finger: compare as sets of (finger, time).
    ours = sorted(zip(m["finger"].tolist(), m["time_s"].tolist()))
    theirs = sorted((i, s["time_s"]) for i, s in steps)
    assert ours == theirs
    by_key = {(i, s["time_s"]): s for i, s in steps}
    n, w = m["block_px"], m["window_px"]
    side = m["cost"].shape[1]
    for j in range(k):
        s = by_key[(int(m["finger"][j]), float(m["time_s"][j]))]
        match = s["matched"]
        assert m["motion_px"][j].tolist() == match["motion_px"]
        assert m["mad"][j] == match["mad"]
        assert bool(m["tangent_observable"][j]) == match["tangent_observable"]
        assert bool(m["normal_observable"][j]) == match["normal_observable"]
        assert int(m["bits"][j]) == match["coding"]["bits"]
        assert m["estimated_error_mm"][j].tolist() == s["estimated_error_mm"]
        # The MAD at the minimum is the surface's smallest evaluated value.
        surface = m["mad_surface"][j]
        assert np.nanmin(surface) <= match["mad"] + 1e-9
        # G_e's mean |.| is the coding's figure.
        assert np.isclose(
            np.abs(m["error"][j].astype(np.float64)).mean(), match["coding"]["mean_abs_error"]
        )
    assert m["reference"].shape == (k, n, n) and m["reference"].dtype == np.uint8
    assert m["window"].shape == (k, w, w) and m["window"].dtype == np.uint8
    assert m["cost"].dtype == np.uint32 and m["cost"].shape == (k, side, side)
    assert m["mad_surface"].shape == (k, side, side)
    assert m["error"].dtype == np.int16 and m["error"].shape == (k, n, n)
    assert m["reconstruction"].shape == (k, n, n)
    assert m["dct_coefficients"].shape[0] == k
    assert w == n + side - 1


def test_an_open_loop_trial_has_no_matches_but_the_shapes(default_scene: grasplab.Scene) -> None:
    o = default_scene.observe_trial(1, loop="open")
    assert o["result"] == default_scene.run_trial(1, loop="open")
    m = o["matches"]
    assert m["motion_px"].shape == (0, 2)
    assert m["reference"].shape == (0, m["block_px"], m["block_px"])
    assert m["window"].shape == (0, m["window_px"], m["window_px"])
    # The pads are still sampled (an open loop hand has them too).
    assert len(o["tactile"]["time_s"]) > 10
    assert any(f["touching"].any() for f in o["tactile"]["fingers"])


def test_observation_is_deterministic(default_scene: grasplab.Scene, observed: dict) -> None:
    again = default_scene.observe_trial(1, loop="closed")
    assert again["result"] == observed["result"]
    for a, b in zip(again["tactile"]["fingers"], observed["tactile"]["fingers"]):
        assert np.array_equal(a["pressure_pa"], b["pressure_pa"])
    assert np.array_equal(again["matches"]["cost"], observed["matches"]["cost"])


def test_observe_takes_the_run_trial_arguments(default_scene: grasplab.Scene) -> None:
    o = default_scene.observe_trial(2, loop="open", errors={"finger_sigma_mm": 1.0})
    assert o["result"] == default_scene.run_trial(2, loop="open", errors={"finger_sigma_mm": 1.0})
    with pytest.raises(ValueError):
        default_scene.observe_trial(2, loop="sideways")
