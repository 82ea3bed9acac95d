"""The weight-free metrics against animations whose answers are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from livesketch import Animation, Sketch, static_animation
from livesketch.metrics import (
    describe_motion,
    evaluate,
    jitter,
    loop_error,
    mean_and_stderr,
    motion_row,
    similarity_to_first,
    stroke_areas,
    stroke_lengths,
    summary,
)

F = 12
EXACT = 1e-6


def line(a, b) -> np.ndarray:
    """A straight cubic from a to b with handles at 1/3 and 2/3 (constant speed)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.stack([a + (b - a) * k / 3 for k in range(4)])


def square_sketch(filled: bool = True) -> Sketch:
    """One closed 40 x 30 rectangle of straight cubics (area 1200, length 140) and an open stroke."""
    corners = [(100, 100), (140, 100), (140, 130), (100, 130)]
    rect = np.concatenate([line(corners[k], corners[(k + 1) % 4])[:3] for k in range(4)])
    sketch = Sketch.from_strokes(
        [rect, np.concatenate([line((60, 200), (90, 180)), line((90, 180), (120, 210))[1:]])], closed=[True, False]
    )
    if filled:
        sketch.fill_opacities[0] = 1.0
    return sketch


def rotate(points: np.ndarray, degrees: float, centre: np.ndarray) -> np.ndarray:
    """Rotate by ``degrees`` clockwise on screen (y down) about ``centre``."""
    a = math.radians(degrees)
    r = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return (points - centre) @ r.T + centre


def test_geometry_of_straight_strokes_is_exact():
    sketch = square_sketch()
    assert stroke_lengths(sketch, sketch.points)[0] == pytest.approx(
        [140.0, math.hypot(30, 20) + math.hypot(30, 30)], abs=EXACT
    )
    assert stroke_areas(sketch, sketch.points)[0, 0] == pytest.approx(1200.0, abs=EXACT)
    # the open stroke is closed by the straight line back to its start: a triangle
    tri = np.array([(60, 200), (90, 180), (120, 210)], float)
    (ax, ay), (bx, by) = tri[1] - tri[0], tri[2] - tri[0]
    expected = abs(ax * by - ay * bx) / 2
    assert stroke_areas(sketch, sketch.points)[0, 1] == pytest.approx(expected, abs=EXACT)


def test_area_of_a_curved_stroke_matches_dense_shoelace():
    k = 0.5522847498 * 50  # four-arc circle of radius 50
    c = np.array([128.0, 128.0])
    pts = (
        np.array(
            [
                (50, 0),
                (50, k),
                (k, 50),
                (0, 50),
                (-k, 50),
                (-50, k),
                (-50, 0),
                (-50, -k),
                (-k, -50),
                (0, -50),
                (k, -50),
                (50, -k),
            ]
        )
        + c
    )
    sketch = Sketch.from_strokes([pts], closed=[True])
    t = np.linspace(0, 1, 20001)[:, None]
    curve = []
    for seg in pts[sketch.segment_index()]:
        curve.append(
            (1 - t) ** 3 * seg[0] + 3 * (1 - t) ** 2 * t * seg[1] + 3 * (1 - t) * t**2 * seg[2] + t**3 * seg[3]
        )
    dense = np.concatenate(curve)
    shoelace = abs(np.sum(dense[:, 0] * np.roll(dense[:, 1], -1) - dense[:, 1] * np.roll(dense[:, 0], -1))) / 2
    length = np.sum(np.linalg.norm(np.diff(dense, axis=0), axis=-1))
    assert stroke_areas(sketch, pts)[0, 0] == pytest.approx(shoelace, rel=1e-7)
    assert stroke_lengths(sketch, pts)[0, 0] == pytest.approx(length, rel=1e-6)
    assert stroke_areas(sketch, pts)[0, 0] == pytest.approx(math.pi * 50**2, rel=1e-3)


def test_pure_translation():
    sketch = square_sketch()
    v = np.array([-3.0, 0.5])
    frames = sketch.points[None] + np.arange(F)[:, None, None] * v
    row = motion_row(sketch, frames)
    assert row["translation_px"] == pytest.approx((F - 1) * v, abs=EXACT)
    assert row["rotation_deg"] == pytest.approx(0, abs=EXACT) and row["scale"] == pytest.approx(1, abs=EXACT)
    assert row["residual_px"] == pytest.approx(0, abs=EXACT) and row["residual_mean_px"] == pytest.approx(0, abs=EXACT)
    speed = float(np.linalg.norm(v))
    assert row["displacement_mean_px"] == pytest.approx(speed * (F - 1) / 2, abs=EXACT)
    assert row["displacement_max_px"] == pytest.approx(speed * (F - 1), abs=EXACT)
    assert row["jitter_px2"] == pytest.approx(0, abs=EXACT)
    assert row["loop_error_px"] == pytest.approx(speed * (F - 1), abs=EXACT)  # does not close
    assert row["step_px"] == pytest.approx(speed, abs=EXACT)
    assert row["length_drift"] == pytest.approx(0, abs=EXACT) and row["area_drift"] == pytest.approx(0, abs=EXACT)
    assert summary(row).startswith(f"moves {100 * speed * (F - 1) / 256:.0f}% of the canvas to the left")


def test_pure_rotation_is_clockwise_positive():
    sketch = square_sketch()
    angles = np.linspace(0, 30, F)
    centre = sketch.points.mean(axis=0)
    frames = np.stack([rotate(sketch.points, a, centre) for a in angles])
    sim = similarity_to_first(frames)
    assert sim.rotation_deg == pytest.approx(angles, abs=EXACT)
    assert sim.scale == pytest.approx(np.ones(F), abs=EXACT) and sim.translation == pytest.approx(
        np.zeros((F, 2)), abs=EXACT
    )
    assert sim.residual_px == pytest.approx(np.zeros(F), abs=EXACT)
    row = motion_row(sketch, frames)
    assert row["length_drift"] == pytest.approx(0, abs=EXACT) and row["area_drift"] == pytest.approx(0, abs=EXACT)
    assert "turns 30 degrees clockwise" in summary(row)
    # the frames turn x towards y: on a y-down screen the point right of the centre goes down (clockwise)
    assert rotate(centre[None] + [10.0, 0.0], 90, centre)[0] == pytest.approx(centre + [0.0, 10.0], abs=EXACT)


def test_pure_scaling_drifts_lengths_and_areas_by_the_factor():
    sketch = square_sketch()
    scales = 1.0 + 0.02 * np.arange(F)
    centre = sketch.points.mean(axis=0)
    frames = (sketch.points - centre)[None] * scales[:, None, None] + centre
    row = motion_row(sketch, frames)
    assert similarity_to_first(frames).scale == pytest.approx(scales, abs=EXACT)
    assert row["scale"] == pytest.approx(scales[-1], abs=EXACT) and row["scale_range"] == pytest.approx(
        [1.0, scales[-1]], abs=EXACT
    )
    assert row["length_drift"] == pytest.approx(np.mean(scales[1:] - 1), abs=EXACT)
    assert row["area_drift"] == pytest.approx(np.mean(scales[1:] ** 2 - 1), abs=EXACT)
    assert f"grows by {100 * (scales[-1] - 1):.0f}%" in summary(row)


def test_sinusoidal_local_wave_is_all_residual():
    n, m, amp = 13, 2, 4.0  # 13 points = one open stroke of 4 segments
    x = np.arange(n) - (n - 1) / 2
    k = 2 * math.pi * m / n
    base = np.stack([128 + 8 * x, np.full(n, 128.0)], axis=1)
    sketch = Sketch.from_strokes([base])
    omega = 2 * math.pi / F
    t = np.arange(F)
    frames = np.repeat(base[None], F, axis=0)
    frames[:, :, 1] += amp * np.sin(omega * t)[:, None] * np.cos(k * x)[None]
    sim = similarity_to_first(frames)
    assert sim.translation == pytest.approx(np.zeros((F, 2)), abs=EXACT)
    assert sim.rotation_deg == pytest.approx(np.zeros(F), abs=EXACT) and sim.scale == pytest.approx(
        np.ones(F), abs=EXACT
    )
    assert sim.residual_px == pytest.approx(amp * np.abs(np.sin(omega * t)) / math.sqrt(2), abs=EXACT)
    row = motion_row(sketch, frames)
    assert row["displacement_max_px"] == pytest.approx(
        amp * np.abs(np.sin(omega * t)).max() * np.abs(np.cos(k * x)).max(), abs=EXACT
    )
    expected_jitter = (
        4 * (1 - math.cos(omega)) ** 2 * amp**2 * np.mean(np.sin(omega * t[1:-1]) ** 2) * np.mean(np.cos(k * x) ** 2)
    )
    assert row["jitter_px2"] == pytest.approx(expected_jitter, abs=EXACT)
    # one full period: the seam from the last frame back to the first is the step sin(-omega) -> 0
    assert row["loop_error_px"] == pytest.approx(amp * math.sin(omega) / math.sqrt(2), abs=EXACT)
    assert "stays in place" in summary(row)


def test_flicker_and_noise_have_the_known_jitter():
    sketch = square_sketch()
    a = 0.75
    flicker = sketch.points[None] + ((-1.0) ** np.arange(F))[:, None, None] * np.array([a, 0.0])
    assert jitter(flicker) == pytest.approx(16 * a * a, abs=EXACT)
    # a steady drift does not add jitter
    assert jitter(flicker + np.arange(F)[:, None, None] * 2.0) == pytest.approx(16 * a * a, abs=EXACT)
    sigma = 0.5
    rng = np.random.default_rng(0)
    noisy = np.repeat(sketch.points[None], 400, axis=0) + rng.normal(0, sigma, (400, sketch.num_points, 2))
    assert jitter(noisy) == pytest.approx(12 * sigma**2, rel=0.03)  # E|d2|^2 = 6 sigma^2 per coordinate


def test_loops_that_close_and_that_do_not():
    sketch = square_sketch()
    r = 10.0
    phase = 2 * math.pi * np.arange(F) / F
    circle = sketch.points[None] + r * np.stack([np.cos(phase), np.sin(phase)], axis=1)[:, None, :]
    assert loop_error(circle) == pytest.approx(2 * r * math.sin(math.pi / F), abs=EXACT)  # like every step
    assert motion_row(sketch, circle)["step_px"] == pytest.approx(2 * r * math.sin(math.pi / F), abs=EXACT)
    half = sketch.points[None] + r * np.stack([np.cos(phase / 2), np.sin(phase / 2)], axis=1)[:, None, :]
    end = math.pi * (F - 1) / F
    assert loop_error(half) == pytest.approx(r * math.hypot(math.cos(end) - 1, math.sin(end)), abs=EXACT)


def test_still_baseline_and_row_keys():
    sketch = square_sketch()
    frames = sketch.points[None] + np.arange(F)[:, None, None] * np.array([1.0, 0.0])
    row = evaluate(Animation(sketch, frames), "a box sliding")
    keys = {
        "frames",
        "translation_px",
        "rotation_deg",
        "scale",
        "residual_px",
        "displacement_mean_px",
        "displacement_max_px",
        "jitter_px2",
        "loop_error_px",
        "length_drift",
        "clip_consistency",
        "xclip_alignment",
        "still",
    }
    assert keys <= set(row)
    assert row["clip_consistency"] is None and row["xclip_alignment"] is None
    still = row["still"]
    assert (
        still["frames"] == F
        and still["displacement_max_px"] == 0
        and still["jitter_px2"] == 0
        and still["loop_error_px"] == 0
    )
    assert motion_row(sketch, static_animation(sketch, 3).frames)["translation_max_px"] == 0
    assert describe_motion(Animation(sketch, frames)) == row["summary"]


def test_mean_and_standard_error():
    sketch = square_sketch()
    rows = [
        motion_row(sketch, sketch.points[None] + np.arange(F)[:, None, None] * np.array([v, 0.0]))
        for v in (1.0, 2.0, 4.0)
    ]
    mean, stderr = mean_and_stderr(rows)
    steps = np.array([1.0, 2.0, 4.0])
    assert mean["step_px"] == pytest.approx(steps.mean(), abs=EXACT)
    assert stderr["step_px"] == pytest.approx(steps.std(ddof=1) / math.sqrt(3), abs=EXACT)
    assert mean["translation_px"] == pytest.approx([steps.mean() * (F - 1), 0.0], abs=EXACT)
    assert mean["clip_consistency"] is None
