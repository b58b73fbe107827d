"""Scene.run_trial: exactly the CLI's results.json entry; deterministic; the loop modes,
the error overrides, recordings and the trials that cannot run."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from conftest import scene_copy

import grasplab


@pytest.mark.parametrize(
    ("scene", "seed", "loop"),
    [
        ("default", 1, None),  # planned from the camera, the scene's closed loop
        ("default", 3, "open"),
        ("triangle", 2, "closed"),  # the scene's own [grasp]
    ],
)
def test_a_trial_is_the_cli_results_entry(scene: str, seed: int, loop: str | None, run_sim) -> None:
    s = grasplab.Scene.load(f"scenes/{scene}.toml")
    args = [f"scenes/{scene}.toml", "--seed", str(seed), "--no-rrd"]
    if loop:
        args += ["--loop", loop]
    cli = run_sim(*args)
    assert cli.returncode == 0, cli.stderr
    results = cli.json("results.json")
    assert results["schema"] == grasplab.RESULTS_SCHEMA
    assert len(results["trials"]) == 1
    ours = s.run_trial(seed, loop=loop)
    assert ours == results["trials"][0]
    assert ours["seed"] == seed and ours["scene"] == scene


def test_the_same_seed_gives_the_same_trial(default_scene: grasplab.Scene) -> None:
    a = default_scene.run_trial(5)
    b = default_scene.run_trial(5)
    assert a == b
    # ... and another seed another draw of the errors.
    c = default_scene.run_trial(6)
    assert c["errors"] != a["errors"]


def test_the_seed_defaults_to_the_scenes(default_scene: grasplab.Scene) -> None:
    assert default_scene.run_trial() == default_scene.run_trial(default_scene.seed)


def test_numpy_integers_are_seeds(default_scene: grasplab.Scene) -> None:
    np = pytest.importorskip("numpy")
    assert default_scene.run_trial(np.int64(3)) == default_scene.run_trial(3)
    assert default_scene.run_trial(np.uint64(3)) == default_scene.run_trial(3)


def test_open_and_closed_loop_share_the_errors_not_the_correction(
    default_scene: grasplab.Scene,
) -> None:
    closed = default_scene.run_trial(1, loop="closed")
    opened = default_scene.run_trial(1, loop="open")
    assert closed["loop_mode"] == "closed" and opened["loop_mode"] == "open"
    # Both loops of a seed draw the same errors (the paired comparison).
    assert closed["errors"] == opened["errors"]
    for f in opened["positioning"]:
        assert f["steps"] == [] and f["correction_mm"] == 0.0
        assert f["error_after_mm"] == f["error_before_mm"]
    assert any(f["steps"] for f in closed["positioning"])
    assert any(s["matched"] for f in closed["positioning"] for s in f["steps"])
    # The default is the scene's own loop mode.
    assert default_scene.run_trial(1) == closed


def test_errors_override_the_scenes_sigma(default_scene: grasplab.Scene) -> None:
    ideal = default_scene.run_trial(4, errors={"finger_sigma_mm": 0.0})
    assert all(v == 0.0 for xy in ideal["errors"]["finger_offsets_mm"] for v in xy)
    # The draws are the same Gaussians scaled by σ: 6 mm gives twice 3 mm's offsets.
    three = default_scene.run_trial(4, errors={"finger_sigma_mm": 3.0})
    six = default_scene.run_trial(4, errors={"finger_sigma_mm": 6.0})
    assert three == default_scene.run_trial(4)  # the scene's own σ is 3 mm
    for a, b in zip(three["errors"]["finger_offsets_mm"], six["errors"]["finger_offsets_mm"]):
        for x, y in zip(a, b):
            assert math.isclose(y, 2 * x, rel_tol=1e-12, abs_tol=1e-12)
    # Other keys: the object moved after the frame.
    moved = default_scene.run_trial(4, errors={"object_sigma_mm": 2.0, "object_sigma_deg": 1.0})
    assert any(v != 0.0 for v in moved["errors"]["object_offset_mm"])
    assert moved["errors"]["object_rotation_deg"] != 0.0


def test_an_override_equals_the_same_sigma_in_the_scene_file(
    tmp_path: Path, default_scene: grasplab.Scene
) -> None:
    edited = grasplab.Scene.load(
        scene_copy(
            tmp_path,
            "default",
            lambda t: t.replace("finger_sigma_mm = 3.0", "finger_sigma_mm = 1.5"),
        )
    )
    assert edited.errors["finger_sigma_mm"] == 1.5
    assert default_scene.run_trial(2, errors={"finger_sigma_mm": 1.5}) == edited.run_trial(2)


# Each key of errors= with its largest accepted value, as the scene loader accepts it.
ERROR_BOUNDS = {
    "finger_sigma_mm": 50.0,
    "object_sigma_mm": 50.0,
    "object_sigma_deg": 45.0,
    "camera_sigma_mm": 50.0,
    "camera_sigma_deg": 45.0,
}


@pytest.mark.parametrize("key", sorted(ERROR_BOUNDS))
def test_error_overrides_accept_what_the_scene_file_accepts(
    key: str, tmp_path: Path, run_sim
) -> None:
    top = ERROR_BOUNDS[key]

    def with_value(v: float):
        def edit(text: str) -> str:
            lines = [ln for ln in text.splitlines() if not ln.startswith(key)]
            i = lines.index("[errors]")
            return "\n".join([*lines[: i + 1], f"{key} = {v}", *lines[i + 1 :]]) + "\n"

        return edit

    # The top of the range loads from a file ...
    grasplab.Scene.load(scene_copy(tmp_path, "default", with_value(top)))
    # ... and just above it is refused by both, in the same words after the file name.
    over = top + 0.5
    path = scene_copy(tmp_path, "default", with_value(over))
    with pytest.raises(grasplab.SceneError) as info:
        grasplab.Scene.load(path)
    assert str(info.value) == run_sim(str(path), "--no-rrd").error()
    scene = grasplab.Scene.load("scenes/default.toml")
    with pytest.raises(ValueError) as refused:
        scene.run_trial(1, errors={key: over})
    assert str(info.value) == f"{path}: {refused.value}"
    with pytest.raises(ValueError):
        scene.run_trial(1, errors={key: -0.1})
    with pytest.raises(ValueError):
        scene.run_trial(1, errors={key: float("nan")})


def test_bad_arguments_are_refused(default_scene: grasplab.Scene) -> None:
    with pytest.raises(ValueError, match='unknown key "finger_sigma"'):
        default_scene.run_trial(1, errors={"finger_sigma": 1.0})
    with pytest.raises(TypeError):
        default_scene.run_trial(1, errors=[("finger_sigma_mm", 1.0)])
    with pytest.raises(TypeError):
        default_scene.run_trial(1, errors={"finger_sigma_mm": "3"})
    with pytest.raises(ValueError, match="loop"):
        default_scene.run_trial(1, loop="both")
    with pytest.raises(ValueError, match="non-negative"):
        default_scene.run_trial(-1)
    with pytest.raises(ValueError, match="non-negative"):
        default_scene.run_trial(2**64)
    with pytest.raises(TypeError):
        default_scene.run_trial(1.5)
    with pytest.raises(TypeError):
        default_scene.run_trial(True)
    with pytest.raises(ValueError, match="record_every"):
        default_scene.run_trial(1, record="x.rrd", record_every=0)
    assert not Path("x.rrd").exists()


def test_a_recorded_trial_equals_an_unrecorded_one(
    default_scene: grasplab.Scene, tmp_path: Path
) -> None:
    rrd = tmp_path / "deeper" / "trial.rrd"
    recorded = default_scene.run_trial(1, record=rrd)
    assert recorded == default_scene.run_trial(1)
    data = rrd.read_bytes()
    assert len(data) > 10_000
    assert data[:4] == b"RRF2"  # rerun's file magic
    # Every step logged: a larger file, the same result.
    dense = tmp_path / "dense.rrd"
    assert default_scene.run_trial(1, record=str(dense), record_every=1) == recorded
    assert dense.stat().st_size > len(data)


def test_a_recording_that_cannot_be_written_is_a_record_error(
    default_scene: grasplab.Scene, tmp_path: Path
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(grasplab.RecordError) as info:
        default_scene.run_trial(1, record=blocker / "trial.rrd")
    assert str(blocker) in str(info.value)


def _camera_off_view(text: str) -> str:
    return text.replace("camera_sigma_mm = 0.0", "camera_sigma_mm = 50.0")


def test_a_trial_that_cannot_run_is_a_trial_error_as_the_cli_says(tmp_path: Path, run_sim) -> None:
    # A camera calibration error of σ = 50 mm moves the view off the object on seed 4:
    # vision finds no object, so the planner has nothing to plan on.
    path = scene_copy(tmp_path, "default", _camera_off_view)
    scene = grasplab.Scene.load(path)
    with pytest.raises(grasplab.TrialError) as info:
        scene.run_trial(4)
    e = info.value
    assert str(e) == run_sim(str(path), "--seed", "4", "--no-rrd").error()
    assert str(e).startswith(f"{path}: vision: ")
    assert (e.scene, e.stage) == (str(path), "pipeline")
    # The same through the override, and through the observer.
    default = grasplab.Scene.load("scenes/default.toml")
    with pytest.raises(grasplab.TrialError):
        default.run_trial(4, errors={"camera_sigma_mm": 50.0})
    with pytest.raises(grasplab.TrialError):
        default.observe_trial(4, errors={"camera_sigma_mm": 50.0})
    with pytest.raises(grasplab.TrialError):
        default.run_trial(4, errors={"camera_sigma_mm": 50.0}, record=tmp_path / "failed.rrd")
    # A trial that failed leaves no partial recording.
    assert not (tmp_path / "failed.rrd").exists()
