"""Scene.load: the library's validation, and its refusals as the CLI prints them."""

from __future__ import annotations

import pickle
import re
from pathlib import Path

import pytest
from conftest import REPO, scene_copy

import grasplab


def test_a_good_scene_loads_with_its_properties(default_scene: grasplab.Scene) -> None:
    s = default_scene
    assert s.name == "default"
    assert s.path == "scenes/default.toml"
    assert s.seed == 1
    assert s.group is None
    assert s.loop_mode == "closed"
    assert s.object == "box"
    assert s.has_grasp is False
    assert s.object_notes == []
    assert s.errors == {
        "finger_sigma_mm": 3.0,
        "object_sigma_mm": 0.0,
        "object_sigma_deg": 0.0,
        "camera_sigma_mm": 0.0,
        "camera_sigma_deg": 0.0,
    }
    assert repr(s) == "Scene(name='default', path='scenes/default.toml')"


def test_scene_keys_reach_the_properties(tmp_path: Path) -> None:
    def edit(text: str) -> str:
        text = text.replace('name = "default"', 'name = "renamed"\ngroup = "boxes"')
        text = text.replace("seed = 1", "seed = 7")
        assert "[closed_loop]\nenabled = true\n" in text
        return text.replace(
            "[closed_loop]\nenabled = true\n", "[closed_loop]\nenabled = false\n", 1
        )

    s = grasplab.Scene.load(scene_copy(tmp_path, "default", edit))
    assert (s.name, s.group, s.seed, s.loop_mode) == ("renamed", "boxes", 7, "open")
    assert s.path == str(tmp_path / "default.toml")
    # A scene with its own grasp.
    assert grasplab.Scene.load("scenes/triangle.toml").has_grasp is True


def test_path_like_and_absolute_paths_load() -> None:
    s = grasplab.Scene.load(REPO / "scenes" / "box.toml")
    assert s.path == str(REPO / "scenes" / "box.toml")
    assert s.name == "box"


def test_exception_hierarchy() -> None:
    for e in (
        grasplab.SceneError,
        grasplab.TrialError,
        grasplab.PlanError,
        grasplab.RenderError,
        grasplab.RecordError,
    ):
        assert issubclass(e, grasplab.GrasplabError)
        assert e.__module__ == "grasplab"
        assert e.__doc__
    assert issubclass(grasplab.GrasplabError, Exception)


def _refusal(path: Path | str, run_sim) -> tuple[grasplab.SceneError, str]:
    """The SceneError of loading `path`, and what `sim` says about the same file."""
    with pytest.raises(grasplab.SceneError) as info:
        grasplab.Scene.load(path)
    return info.value, run_sim(str(path), "--no-rrd").error()


def test_a_value_out_of_range_names_file_and_key_as_the_cli(tmp_path: Path, run_sim) -> None:
    path = scene_copy(tmp_path, "default", lambda t: t.replace("mass_kg = 0.1", "mass_kg = 1e300"))
    e, cli = _refusal(path, run_sim)
    assert str(e) == cli
    assert str(e) == f"{path}: `object.mass_kg`: must lie in [0.001, 50] kg, got 1e300"
    assert (e.kind, e.path, e.key, e.line, e.column) == (
        "invalid",
        str(path),
        "object.mass_kg",
        None,
        None,
    )


def test_an_unknown_key_is_a_parse_error_with_its_position(tmp_path: Path, run_sim) -> None:
    path = scene_copy(
        tmp_path, "default", lambda t: t.replace("[object]", "[object]\nmass_gk = 3", 1)
    )
    e, cli = _refusal(path, run_sim)
    assert str(e) == cli
    assert e.kind == "parse" and e.path == str(path) and e.key is None
    assert "mass_gk" in str(e)
    text = path.read_text(encoding="utf-8").splitlines()
    assert text[e.line - 1].startswith("mass_gk")
    assert e.column == 1
    assert str(e).startswith(f"{path}:{e.line}:{e.column}: ")


def test_a_value_of_the_wrong_type_names_its_key(tmp_path: Path, run_sim) -> None:
    path = scene_copy(
        tmp_path,
        "default",
        lambda t: t.replace("position_mm = [0.0, 0.0]", "position_mm = [0.0, 0.0, 1.0]", 1),
    )
    e, cli = _refusal(path, run_sim)
    assert str(e) == cli
    assert "object.position_mm" in str(e)


def test_a_missing_file_is_an_io_error(tmp_path: Path, run_sim) -> None:
    path = tmp_path / "nope.toml"
    e, cli = _refusal(path, run_sim)
    assert str(e) == cli
    assert e.kind == "io" and e.path == str(path)
    assert str(e).startswith(f"{path}: ")


def test_a_directory_is_refused_without_reading_it(tmp_path: Path, run_sim) -> None:
    e, cli = _refusal(tmp_path, run_sim)
    assert str(e) == cli
    assert e.kind == "io"


def test_a_bad_asset_names_the_asset_file(tmp_path: Path, run_sim) -> None:
    asset = tmp_path / "broken_box.toml"
    original = (REPO / "assets" / "objects" / "box.toml").read_text(encoding="utf-8")
    # A self-intersecting outline (a bow tie).
    outline = re.sub(
        r"vertices_mm\s*=\s*\[.*?\]\s*\]",
        "vertices_mm = [[0, 0], [10, 10], [10, 0], [0, 10]]",
        original,
        flags=re.S,
    )
    assert outline != original, "the box asset's vertices key changed"
    asset.write_text(outline, encoding="utf-8")
    path = scene_copy(
        tmp_path, "default", lambda t: t.replace(f'"{REPO}/assets/objects/box.toml"', f'"{asset}"')
    )
    e, cli = _refusal(path, run_sim)
    assert str(e) == cli
    assert e.path == str(asset)
    assert e.kind in ("polygon", "invalid")
    assert e.key is not None and e.key in str(e)


def test_scene_errors_are_grasplab_errors(tmp_path: Path) -> None:
    with pytest.raises(grasplab.GrasplabError):
        grasplab.Scene.load(tmp_path / "missing.toml")


def test_a_scene_pickles_as_a_reload(default_scene: grasplab.Scene) -> None:
    again = pickle.loads(pickle.dumps(default_scene))
    assert isinstance(again, grasplab.Scene)
    assert (again.name, again.path, again.seed) == (
        default_scene.name,
        default_scene.path,
        default_scene.seed,
    )
    assert again.run_trial(2) == default_scene.run_trial(2)


def test_everything_public_has_a_docstring() -> None:
    assert grasplab.__doc__
    assert grasplab.Scene.__doc__
    for name in dir(grasplab.Scene):
        if not name.startswith("_"):
            assert getattr(grasplab.Scene, name).__doc__, name
    assert re.fullmatch(r"\d+\.\d+\.\d+.*", grasplab.__version__)
    assert grasplab.RESULTS_SCHEMA.startswith("grasplab.results/")


def test_the_typed_views_import_at_run_time() -> None:
    import typing

    import grasplab.types as t

    hints = typing.get_type_hints(t.Observation)
    assert set(hints) == {"result", "tactile", "matches"}
    assert set(typing.get_type_hints(t.ErrorOverrides)) == set(
        grasplab.Scene.load("scenes/box.toml").errors
    )
