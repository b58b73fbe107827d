"""Scene.plan and Scene.render: the CLI's grasp_map.json and camera frame."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

import grasplab


def read_grey_png(path: Path) -> np.ndarray:
    """An 8-bit greyscale, non-interlaced PNG (what the CLI writes for the camera frame)
    as a (height, width) uint8 array: enough PNG to check a frame without an image
    library."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
    assert header is not None
    width, height, depth, colour, _, _, interlace = header
    assert (depth, colour, interlace) == (8, 0, 0), header
    raw = zlib.decompress(idat)
    out = np.zeros((height, width), dtype=np.int32)
    prev = np.zeros(width, dtype=np.int32)
    stride = width + 1
    for y in range(height):
        kind, line = (
            raw[y * stride],
            np.frombuffer(raw[y * stride + 1 : (y + 1) * stride], dtype=np.uint8),
        )
        row = line.astype(np.int32)
        if kind == 1:  # Sub
            for x in range(1, width):
                row[x] = (row[x] + row[x - 1]) & 0xFF
        elif kind == 2:  # Up
            row = (row + prev) & 0xFF
        elif kind == 3:  # Average
            for x in range(width):
                left = row[x - 1] if x else 0
                row[x] = (row[x] + (left + prev[x]) // 2) & 0xFF
        elif kind == 4:  # Paeth
            for x in range(width):
                a = row[x - 1] if x else 0
                b = prev[x]
                c = prev[x - 1] if x else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                row[x] = (row[x] + pred) & 0xFF
        else:
            assert kind == 0, kind
        out[y] = row
        prev = row
    return out.astype(np.uint8)


@pytest.mark.parametrize("seed", [1, 9])
def test_plan_and_render_are_the_clis(
    seed: int, default_scene: grasplab.Scene, run_sim, tmp_path: Path
) -> None:
    frame_png = tmp_path / f"view{seed}.png"
    cli = run_sim(
        "scenes/default.toml", "--plan-only", "--seed", str(seed), "--frame", str(frame_png)
    )
    assert cli.returncode == 0, cli.stderr
    assert default_scene.plan(seed=seed) == cli.json("grasp_map.json")
    frame = default_scene.render(seed)
    assert frame.dtype == np.uint8
    assert np.array_equal(frame, read_grey_png(frame_png))


def test_plan_on_the_true_polygon_is_the_clis(default_scene: grasplab.Scene, run_sim) -> None:
    cli = run_sim("scenes/default.toml", "--plan-only", "--true-polygon")
    assert cli.returncode == 0, cli.stderr
    assert default_scene.plan(true_polygon=True) == cli.json("grasp_map.json")


def test_the_grasp_map_has_its_structure(default_scene: grasplab.Scene) -> None:
    m = default_scene.plan()
    for key in ("com", "regions", "contact_points", "candidates", "selected", "best"):
        assert key in m, key
    assert m["best"], "the box has force-closure grasps"
    assert len(m["com"]) == 2
    assert m["fingertip_radius_m"] > 0
    # The trial executes the map's best grasp: its contacts are the planned ones.
    trial = default_scene.run_trial(default_scene.seed)
    assert trial["grasp"]["source"] == "planner"
    # Planning is deterministic, and the seed (camera noise) is an argument.
    assert default_scene.plan() == default_scene.plan(seed=default_scene.seed)
    assert default_scene.plan(true_polygon=True) == default_scene.plan(true_polygon=True, seed=99)


def test_render_gives_the_camera_frame(default_scene: grasplab.Scene) -> None:
    frame = default_scene.render()
    assert frame.shape == (144, 176)  # QCIF
    assert frame.dtype == np.uint8
    assert frame.flags["C_CONTIGUOUS"]
    # The object is in view: two grey levels at least (object and table).
    assert frame.min() < frame.max()
    assert np.array_equal(frame, default_scene.render(default_scene.seed))
    assert np.array_equal(frame, default_scene.render())


def test_bad_seeds_are_refused_by_plan_and_render(default_scene: grasplab.Scene) -> None:
    with pytest.raises(ValueError):
        default_scene.render(-3)
    with pytest.raises(ValueError):
        default_scene.plan(seed=-3)
