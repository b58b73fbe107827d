"""Typed views of what ``grasplab`` returns: the dicts of ``Scene.observe_trial`` and
the ``errors=`` overrides, for type checkers and editors.

At run time the results are plain dicts; these classes only describe them. The trial
and grasp-map dicts are typed ``dict[str, Any]``: their structure is the JSON Schema in
the repository's ``schemas/`` (``results.schema.json``, the ``trials`` items;
``grasp_map.schema.json``). ::

    from grasplab.types import Observation

    seen: Observation = scene.observe_trial(1)
"""

from __future__ import annotations

from typing import Any, Literal, TypedDict

import numpy as np
import numpy.typing as npt

__all__ = [
    "ErrorOverrides",
    "FingerFrames",
    "LoopMode",
    "MatchRecord",
    "Observation",
    "TactileRecord",
]

LoopMode = Literal["closed", "open"]
"""Whether a trial corrects its fingers by touch (``"closed"``) or not (``"open"``)."""


class ErrorOverrides(TypedDict, total=False):
    """Overrides of a scene's ``[errors]`` σ (per axis of a zero-mean Gaussian), in the
    scene file's units and ranges; keys not given keep the scene's value."""

    finger_sigma_mm: float
    """Per-finger calibration error, [0, 50] mm."""
    object_sigma_mm: float
    """Object displaced after the camera frame, [0, 50] mm."""
    object_sigma_deg: float
    """... and turned, [0, 45] degrees."""
    camera_sigma_mm: float
    """Camera calibration offset drawn per trial, [0, 50] mm."""
    camera_sigma_deg: float
    """... and rotation, [0, 45] degrees."""


class FingerFrames(TypedDict):
    """One pad's samples, ``n`` = the number of tactile samples of the trial."""

    pressure_pa: npt.NDArray[np.float32]
    """Sensed frames, ``(n, rows, cols)`` pressures in Pa (row along the pad's inward
    normal v, column along its tangent u)."""
    ideal_pressure_pa: npt.NDArray[np.float32]
    """The noise-free frames the sensor model was applied to, ``(n, rows, cols)``."""
    touching: npt.NDArray[np.bool_]
    """Whether the fingertip touched the object at each sample, ``(n,)``."""
    normal_force_n: npt.NDArray[np.float64]
    """The physics normal force of the fingertip, N, ``(n,)``."""
    total_force_n: npt.NDArray[np.float64]
    """Σ p·A over the sensed frame, N, ``(n,)``."""
    pad_pose: npt.NDArray[np.float64]
    """The pad frame in the world at each sample, ``(n, 3)``: x, y (m), angle (rad)."""


class TactileRecord(TypedDict):
    """Every tactile sample of a trial (the pads sample at their own frame rate)."""

    rows: int
    cols: int
    tactel_area_m2: float
    frame_period_s: float
    time_s: npt.NDArray[np.float64]
    """Simulated time of each sample, s, ``(n,)``."""
    step: npt.NDArray[np.uint64]
    """Physics step of each sample, ``(n,)``."""
    phase: list[Literal["approach", "squeeze", "settle", "disturb"]]
    """The trial phase of each sample."""
    fingers: list[FingerFrames]
    """f1, f2, f3."""


class MatchRecord(TypedDict):
    """Every tactile–visual match of the closed loop, stacked: ``m`` matches in the order
    they ran (``m = 0`` in open loop; the shapes keep their other dimensions). N is the
    block (the tactile frame's side), W = N + 2p the camera window, S = 2p + 1 the search
    surface's side."""

    block_px: int
    window_px: int
    finger: npt.NDArray[np.int64]
    """0 = f1, ``(m,)``."""
    iteration: npt.NDArray[np.int64]
    """Correction iteration (0 = the first touch), ``(m,)``."""
    time_s: npt.NDArray[np.float64]
    motion_px: npt.NDArray[np.float64]
    """Motion vector, tactels (along the pad's tangent u, along its inward normal v),
    ``(m, 2)``."""
    mad: npt.NDArray[np.float64]
    """MAD at the minimum, grey levels, ``(m,)``."""
    recentred: npt.NDArray[np.int64]
    tangent_observable: npt.NDArray[np.bool_]
    normal_observable: npt.NDArray[np.bool_]
    weak: npt.NDArray[np.bool_]
    out_of_range: npt.NDArray[np.bool_]
    estimated_error_mm: npt.NDArray[np.float64]
    """The hand's estimated positioning error after the match (tangential, normal), mm,
    ``(m, 2)``."""
    bits: npt.NDArray[np.int64]
    """Size of the coded G_e (baseline JPEG, headers included), bits, ``(m,)``."""
    psnr_db: npt.NDArray[np.float64]
    """PSNR of the decoded G_e, dB (NaN where the reconstruction is exact), ``(m,)``."""
    reference: npt.NDArray[np.uint8]
    """The tactile block, ``(m, N, N)`` grey."""
    window: npt.NDArray[np.uint8]
    """The camera window around the believed contact, ``(m, W, W)`` grey."""
    cost: npt.NDArray[np.uint32]
    """The SAD surface, ``(m, S, S)``, row = dy + p, column = dx + p; ``2**32 - 1`` where
    a fast search did not evaluate the shift."""
    mad_surface: npt.NDArray[np.float64]
    """``cost / N²`` (NaN where not evaluated), ``(m, S, S)``."""
    error: npt.NDArray[np.int16]
    """G_e, signed grey levels, ``(m, N, N)``."""
    reconstruction: npt.NDArray[np.int16]
    """The decoded G_e, ``(m, N, N)``."""
    dct_coefficients: npt.NDArray[np.int16]
    """G_e's quantized DCT coefficients, zig-zag order, 8 x 8 block after block,
    ``(m, blocks * 64)``."""


class Observation(TypedDict):
    """What ``Scene.observe_trial`` returns."""

    result: dict[str, Any]
    """The trial's ``results.json`` entry, equal to ``run_trial``'s."""
    tactile: TactileRecord
    matches: MatchRecord
