"""The fifteen motion classes (``livesketch.metrics.motion_classes``) on analytic clips.

Each motion is generated here from its definition (not by the toy world) on two point sets, a
grid-like drawing and a random sketch-like cloud, at both ends of the amplitudes the issue names
(sway top moving 10-20 % of the side, wave 4-8 %, bounce >= 8 %, wobble >= 15 degrees, pulse >=
15 %) and at 8 and 12 frames; every clip must be named as itself and as nothing else (the
15 x 15 confusion is diagonal). Then the edge cases each rule exists for.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import pytest

from livesketch.bench import follow
from livesketch.metrics import motion_classes as mc

C = 256.0
#: every motion's amplitudes: the top's sway range, the flap's tip range, the wave's amplitude and
#: the bounce's range (fractions of the side), the wobble's range (degrees), the pulse's scale ratio
AMPLITUDES = {
    "swaying": (0.10, 0.20),
    "waving": (0.04, 0.08),
    "flapping": (0.08, 0.16),
    "bouncing": (0.09, 0.15),
    "wobbling": (17.0, 30.0),
    "pulsing": (1.17, 1.4),
}
MOTIONS = (*mc.NON_RIGID, *mc.PERIODIC, *mc.RIGID)


def grid() -> np.ndarray:
    """A grid-like drawing: 7 horizontal and 7 vertical lines of 13 points, half the side wide."""
    xs, along = np.linspace(-1, 1, 7), np.linspace(-1, 1, 13)
    pts = [(x, y) for x in xs for y in along] + [(x, y) for y in xs for x in along]
    return 128.0 + 0.25 * C * np.array(pts)


def cloud(seed: int = 0) -> np.ndarray:
    """A sketch-like cloud: 12 random-walk strokes of 7 points, off centre and wider than tall."""
    rng = np.random.default_rng(seed)
    pts = []
    for _ in range(12):
        pts.append(rng.uniform(-1, 1, 2))
        for _ in range(6):
            pts.append(pts[-1] + rng.normal(0, 0.25, 2))
    return 120.0 + 0.3 * C * np.clip(np.array(pts), -1.2, 1.2) * [1.0, 0.8]


POINTS = {"grid": grid(), "cloud": cloud()}


def box(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = points.min(axis=0), points.max(axis=0)
    return 2 * (points[:, 0] - lo[0]) / (hi[0] - lo[0]) - 1, (hi[1] - points[:, 1]) / (hi[1] - lo[1])


def turned(points: np.ndarray, angle: np.ndarray) -> np.ndarray:
    c = points.mean(axis=0)
    q = points - c
    cos, sin = np.cos(angle)[:, None], np.sin(angle)[:, None]
    return c + np.stack([cos * q[:, 0] - sin * q[:, 1], sin * q[:, 0] + cos * q[:, 1]], axis=-1)


def clip(points: np.ndarray, motion: str, amplitude: float | None = None, frames: int = 8) -> np.ndarray:
    """(frames, N, 2): one-way motions linear in time over the clip, periodic and non-rigid ones
    one cycle ``sin(2 pi f / frames)`` (a loop)."""
    f = np.arange(frames)
    ramp, cycle = f / (frames - 1), np.sin(2 * np.pi * f / frames)
    c = points.mean(axis=0)
    u, v = box(points)
    zero = np.zeros((frames, len(points)))
    if motion in ("left", "right", "up", "down"):
        step = {"left": (-1, 0), "right": (1, 0), "up": (0, -1), "down": (0, 1)}[motion]
        return points + ramp[:, None, None] * 0.2 * C * np.array(step)
    if motion in ("clockwise", "counterclockwise"):
        return turned(points, math.radians(30.0 if motion == "clockwise" else -30.0) * ramp)
    if motion in ("growing", "shrinking"):
        return c + (points - c) * (1.3 if motion == "growing" else 0.75) ** ramp[:, None, None]
    if motion == "still":
        return np.repeat(points[None], frames, axis=0)
    if motion == "bouncing":
        return points + np.stack([zero, zero - amplitude / 2 * C * cycle[:, None]], axis=-1)
    if motion == "wobbling":
        return turned(points, math.radians(amplitude / 2) * cycle)
    if motion == "pulsing":
        return c + (points - c) * amplitude ** (cycle[:, None, None] / 2)
    if motion == "swaying":
        return points + np.stack([amplitude / 2 * C * cycle[:, None] * v**2, zero], axis=-1)
    if motion == "flapping":
        return points + np.stack([zero, -amplitude / 2 * C * cycle[:, None] * np.abs(u)], axis=-1)
    if motion == "waving":
        phase = 2 * np.pi * f[:, None] / frames
        return points + np.stack([zero, amplitude * C * np.sin(2 * np.pi * u - phase)], axis=-1)
    raise AssertionError(motion)


def cases():
    for name, points in POINTS.items():
        for motion in MOTIONS:
            for amplitude in AMPLITUDES.get(motion, (None,)):
                for frames in (8, 12):
                    yield name, motion, amplitude, frames, clip(points, motion, amplitude, frames)


def test_every_motion_is_named_as_itself_and_no_other():
    """The 15 x 15 confusion over both point sets, both amplitudes and both frame counts is diagonal."""
    confusion = {m: {} for m in MOTIONS}
    wrong = []
    for name, motion, amplitude, frames, points in cases():
        got = mc.classify(points, C)
        confusion[motion][got] = confusion[motion].get(got, 0) + 1
        if got != motion:
            wrong.append((name, motion, amplitude, frames, got))
    assert not wrong, wrong
    assert all(set(row) == {m} for m, row in confusion.items())
    assert set(MOTIONS) | {"unclear"} == set(mc.NAMES)


@pytest.mark.parametrize("motion", mc.NON_RIGID)
def test_a_non_rigid_motion_is_explained_by_its_own_generators(motion):
    """Its generators explain the similarity's residual (>= 99 %), and leave nothing of it."""
    for points in POINTS.values():
        frames = clip(points, motion, AMPLITUDES[motion][0])
        explained = mc.NON_RIGID_RULES[motion](frames, C)
        assert explained is not None and explained > 0.99
        assert mc.residual_after(frames, C, motion) < 1e-6
        assert mc.residual_after(frames, C, "still") > 0.003  # the similarity alone leaves it


def test_bench_follow_names_every_clip_with_the_fifteen_rules_and_measures_its_look():
    """``bench follow`` measures a clip as the rules name it, and the look its own motion leaves:
    nothing for these exact clips, but the similarity's residual for a non-rigid one measured as
    if it had been prompted to stay still."""
    for name, motion, amplitude, frames, points in cases():
        got = follow.measure(points, C, prompted=motion)
        assert got.motion == motion, (name, motion, amplitude, frames, got.motion)
        assert got.look_pct < 1e-4, (name, motion, got.look_pct)
    swayed = clip(POINTS["grid"], "swaying", 0.2)
    assert follow.measure(swayed, C, prompted="still").look_pct > 0.3


def test_a_report_is_summarised_by_kind_of_motion():
    rows = [
        {"prompt": "left", "measured": "left", "look_pct": 1.0},
        {"prompt": "still", "measured": "left", "look_pct": 2.0},
        {"prompt": "waving", "measured": "waving", "look_pct": 0.5},
        {"prompt": "bouncing", "measured": "up", "look_pct": 0.1},
    ]
    kinds = follow.kinds(rows)
    assert kinds["accuracy_by_kind"] == {"rigid": 0.5, "periodic": 0.0, "non_rigid": 1.0}
    assert kinds["look_pct_by_kind"] == {"rigid": 1.5, "periodic": 0.1, "non_rigid": 0.5}
    assert kinds["look_pct"] == 0.9


def test_a_one_way_translation_is_not_bouncing():
    for points in POINTS.values():
        frames = clip(points, "up")
        assert np.ptp(mc.mean_pose_tracks(frames, C)["cy"]) >= mc.BOUNCE  # the range alone would pass
        assert not mc.bouncing(frames, C)
        assert mc.classify(frames, C) == "up"


def test_a_half_sway_that_does_not_come_back_is_not_swaying():
    for points in POINTS.values():
        u, v = box(points)
        ramp = np.linspace(0.0, 1.0, 8)[:, None]
        frames = points + np.stack([0.15 * C * ramp * v**2, 0 * ramp * v], axis=-1)
        explained, coef, _ = mc.joint_fit(frames, C, "swaying")
        assert explained > 0.99 and np.ptp(coef.sum(axis=1)) >= mc.SWAY  # a sway's shape and range
        assert mc.swaying(frames, C) is None
        assert mc.classify(frames, C) != "swaying"


def test_a_standing_wave_is_not_waving():
    for points in POINTS.values():
        u, _ = box(points)
        f = np.arange(8)[:, None]
        y = 0.06 * C * np.sin(2 * np.pi * u) * np.sin(2 * np.pi * f / 8)
        frames = points + np.stack([0 * y, y], axis=-1)
        explained, coef, _ = mc.joint_fit(frames, C, "waving", 2 * np.pi)
        assert explained > 0.99 and np.mean(np.hypot(*coef.T)) >= mc.WAVE  # a wave's shape and amplitude
        assert mc.waving(frames, C) is None
        assert mc.classify(frames, C) != "waving"


def test_a_flap_buried_in_noise_is_not_flapping():
    """The coefficient's range passes, but the flap explains under half of what moves."""
    points = POINTS["cloud"]
    noise = np.random.default_rng(1).normal(0.0, 0.03 * C, (8, *points.shape))
    frames = clip(points, "flapping", 0.16) + noise
    explained, coef, _ = mc.joint_fit(frames, C, "flapping")
    assert explained < mc.EXPLAINED and mc.returns(coef[:, 0], mc.FLAP)
    assert mc.classify(frames, C) != "flapping"


def test_non_rigid_and_periodic_motions_win_over_a_drift():
    """The order: a flap or a wobble while the drawing also drifts one way is the flap or the
    wobble, though the first-to-last similarity names the drift."""
    points = POINTS["grid"]
    drift = np.linspace(0.0, 1.0, 8)[:, None, None] * np.array([0.0, -0.15 * C])
    flap = clip(points, "flapping", 0.12) + drift
    assert mc.rigid(flap, C) == "up" and mc.classify(flap, C) == "flapping"
    wobble = clip(points, "wobbling", 30.0) + drift[..., ::-1]
    assert mc.rigid(wobble, C) == "left" and mc.classify(wobble, C) == "wobbling"


def test_still_is_still_and_bad_shapes_are_refused():
    for points in POINTS.values():
        assert mc.classify(np.repeat(points[None], 8, axis=0), C) == "still"
    assert mc.classify(np.zeros((8, 1, 2)), C) == "still"  # one point: no box, no turn, no scale
    with pytest.raises(ValueError, match="shape"):
        mc.classify(np.zeros((8, 5)), C)
    with pytest.raises(ValueError, match="unknown motion"):
        mc.residual_after(np.zeros((8, 5, 2)), C, "dancing")


def test_shards_of_a_follow_run_animate_every_pair_once():
    sketches, motions = [f"s{i}.svg" for i in range(5)], list(mc.PHRASES)[:15]
    whole = follow.shard_pairs(sketches, motions)
    shards = [follow.shard_pairs(sketches, motions, (k, 3)) for k in (1, 2, 3)]
    assert sorted(p for shard in shards for p in shard) == sorted(whole) and len(whole) == 75
    assert all(len({m for _, m in shard}) == 15 for shard in shards)  # each shard a mix of every motion
    parser = argparse.ArgumentParser()
    follow.register(parser.add_subparsers())
    assert parser.parse_args(["follow", "--shard", "2/3"]).shard == (2, 3)
    for wrong in ("0/3", "4/3", "x"):
        with pytest.raises(SystemExit):
            parser.parse_args(["follow", "--shard", wrong])
