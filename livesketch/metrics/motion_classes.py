"""The fifteen motion classes, named from an animation's control points alone (no renderer, no model).

Input: F frames of N control points (F, N, 2) in canvas pixels (y down) and the canvas side C;
every length below is a fraction of C. One function per rule, applied in :func:`classify`'s order:
the non-rigid motions, then bouncing, wobbling, pulsing, then the nine rigid motions.

*Rigid* (:func:`rigid_motion`): the least-squares similarity (Umeyama) from the first frame to the
last. A centroid move >= 0.10 names left / right / up / down (the larger axis), |angle| >= 15
degrees clockwise / counterclockwise (clockwise on screen), a scale change >= 15 % growing /
shrinking; the largest ratio to its threshold wins; all three below a third of their thresholds
is ``still``, anything else ``unclear``.

*Periodic* (:func:`bouncing`, :func:`wobbling`, :func:`pulsing`): the similarity from the mean
pose (every point's mean over the frames) to each frame gives tracks of the centroid ``(cx, cy)``,
the angle and the log-scale. A track *returns* (:func:`returns`) when its range reaches the
threshold, its maximum or minimum lies strictly inside the clip, and ``|last - first| <=
range / 2``: it goes and comes back, where a one-way motion has its extremes at the ends.
Bouncing: ``cy`` returns with range >= 0.08 and ``range(cy) >= 2 range(cx)``; wobbling: the
angle returns with range >= 15 degrees; pulsing: the log-scale returns with range >= log 1.15.

*Non-rigid* (:func:`swaying`, :func:`flapping`, :func:`waving`): what the similarity leaves,
``r_f`` (N x 2 per frame), is fitted jointly on the similarity's four generators at the mean pose
``m`` with centroid ``c`` (``(1, 0)``, ``(0, 1)``, rotation ``(-(y - c_y), x - c_x)``, scale
``m - c``) plus one motion's generators, on the mean pose's box coordinates ``u`` in [-1, 1] left
to right and ``v`` in [0, 1] from the lowest point (largest y) up. *Explained* is the share of
``sum_f |r_f|^2`` the joint least-squares fit removes. Generators and conditions:

- swaying: ``(v, 0)`` and ``(v^2, 0)``, a sideways bend growing with height; the top's offset
  from the base (the sum of the two coefficients) returns with range >= 0.03;
- flapping: ``(0, |u|)``, both sides up and down together; its coefficient returns with range
  >= 0.03;
- waving: ``(0, sin k u)`` and ``(0, cos k u)`` with ``k`` = pi or 2 pi, whichever explains more;
  the wave travels: its phase ``atan2(cos coefficient, sin coefficient)``, unwrapped, moves the
  same way on >= 80 % of the frame steps and by >= pi / 2 in all, at a mean amplitude
  ``mean_f sqrt(a_f^2 + b_f^2)`` >= 0.02. (``y = A sin(k u - w t)`` has phase ``-w t``; a standing
  wave ``A sin(k u) sin(w t)`` keeps its phase and is no wave.)

A non-rigid motion is named when it explains >= 50 % and its condition holds; the best explained
of those wins.
"""

from __future__ import annotations

import math

import numpy as np

from livesketch.metrics.motion import fit_similarity

#: rigid thresholds: centroid move (fraction of the side), degrees, relative scale change
TRANSLATION, ROTATION_DEG, SCALE = 0.10, 15.0, 0.15
#: periodic thresholds: range of cy (fraction of the side), of the angle (degrees), of the log-scale
BOUNCE, WOBBLE_DEG, PULSE = 0.08, 15.0, math.log(1.15)
#: non-rigid thresholds: the share of the residual's energy explained, the sway and flap ranges,
#: the wave's mean amplitude, its net travel (radians) and the share of steps moving one way
EXPLAINED, SWAY, FLAP, WAVE, WAVE_TRAVEL, WAVE_STEADY = 0.5, 0.03, 0.03, 0.02, math.pi / 2, 0.8
#: the wave numbers a wave is fitted with
WAVE_NUMBERS = (math.pi, 2.0 * math.pi)
#: a phase step smaller than this (radians) is no move (a standing wave's phase is round-off)
STILL_STEP = 1e-9

RIGID = ("left", "right", "up", "down", "clockwise", "counterclockwise", "growing", "shrinking", "still")
PERIODIC = ("bouncing", "wobbling", "pulsing")
NON_RIGID = ("swaying", "waving", "flapping")
#: every name :func:`classify` returns
NAMES = (*NON_RIGID, *PERIODIC, *RIGID, "unclear")
#: name -> the phrase a prompt uses for it (the toy world's vocabulary is these) and what ``unclear`` says
PHRASES = {
    "left": "moving to the left",
    "right": "moving to the right",
    "up": "moving up",
    "down": "moving down",
    "clockwise": "rotating clockwise",
    "counterclockwise": "rotating counterclockwise",
    "growing": "growing",
    "shrinking": "shrinking",
    "still": "staying still",
    "bouncing": "bouncing up and down",
    "wobbling": "wobbling",
    "pulsing": "pulsing",
    "swaying": "swaying from side to side",
    "waving": "waving",
    "flapping": "flapping",
    "unclear": "no clear motion",
}


def _frames(frames: np.ndarray) -> np.ndarray:
    frames = np.asarray(frames, dtype=np.float64)
    if frames.ndim != 3 or frames.shape[-1] != 2 or frames.shape[1] < 1:
        raise ValueError(f"frames must have shape (F, N, 2); got {frames.shape}")
    return frames


def rigid_motion(dx: float, dy: float, angle_deg: float, scale: float, canvas: float) -> str:
    """The rigid motion name (or ``still`` / ``unclear``) of a first-to-last similarity: centroid
    move ``(dx, dy)`` px, angle (clockwise positive), scale factor."""
    ratios = {
        "translation": max(abs(dx), abs(dy)) / (TRANSLATION * canvas),
        "rotation": abs(angle_deg) / ROTATION_DEG,
        "scale": abs(scale - 1.0) / SCALE,
    }
    kind = max(ratios, key=ratios.__getitem__)
    if ratios[kind] < 1.0:
        return "still" if ratios[kind] < 1.0 / 3.0 else "unclear"
    if kind == "translation":
        if abs(dx) >= abs(dy):
            return "right" if dx > 0 else "left"
        return "down" if dy > 0 else "up"
    if kind == "rotation":
        return "clockwise" if angle_deg > 0 else "counterclockwise"
    return "growing" if scale > 1.0 else "shrinking"


def rigid(frames: np.ndarray, canvas: float) -> str:
    """:func:`rigid_motion` of the similarity from the first frame to the last."""
    frames = _frames(frames)
    sim = fit_similarity(frames[0], frames[-1:])[0]
    dx, dy = sim.translation[0]
    return rigid_motion(float(dx), float(dy), float(sim.rotation_deg[0]), float(sim.scale[0]), canvas)


def returns(track: np.ndarray, threshold: float) -> bool:
    """Whether a per-frame track goes and comes back: its range reaches ``threshold``, its maximum
    or minimum lies strictly inside the clip, and its ends are at most half the range apart."""
    track = np.asarray(track, dtype=np.float64)
    span = float(track.max() - track.min())
    inside = 0 < int(np.argmax(track)) < len(track) - 1 or 0 < int(np.argmin(track)) < len(track) - 1
    return span >= threshold and inside and abs(float(track[-1] - track[0])) <= span / 2.0


def mean_pose_tracks(frames: np.ndarray, canvas: float) -> dict[str, np.ndarray]:
    """Per-frame tracks of the similarity from the mean pose: ``cx``, ``cy`` (fractions of the
    side), ``angle_deg`` and ``log_scale``."""
    frames = _frames(frames)
    sim = fit_similarity(frames.mean(axis=0), frames)[0]
    centre = frames.mean(axis=1) / canvas
    return {"cx": centre[:, 0], "cy": centre[:, 1], "angle_deg": sim.rotation_deg, "log_scale": np.log(sim.scale)}


def bouncing(frames: np.ndarray, canvas: float) -> bool:
    """``cy`` returns with range >= 0.08 and at least twice the range of ``cx``."""
    t = mean_pose_tracks(frames, canvas)
    return returns(t["cy"], BOUNCE) and np.ptp(t["cy"]) >= 2.0 * np.ptp(t["cx"])


def wobbling(frames: np.ndarray, canvas: float) -> bool:
    """The angle returns with range >= 15 degrees."""
    return returns(mean_pose_tracks(frames, canvas)["angle_deg"], WOBBLE_DEG)


def pulsing(frames: np.ndarray, canvas: float) -> bool:
    """The log-scale returns with range >= log 1.15."""
    return returns(mean_pose_tracks(frames, canvas)["log_scale"], PULSE)


def _box(mean: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``u`` in [-1, 1] across the box's width and ``v`` in [0, 1] up its height (0 at the lowest)."""
    low, high = mean.min(axis=0), mean.max(axis=0)
    width, height = np.where(high - low > 0, high - low, 1.0)
    return 2.0 * (mean[:, 0] - low[0]) / width - 1.0, (high[1] - mean[:, 1]) / height


def _generators(motion: str, u: np.ndarray, v: np.ndarray, k: float) -> list[np.ndarray]:
    """The (N, 2) generators of a non-rigid motion on the box coordinates."""
    zero = np.zeros_like(u)
    if motion == "swaying":
        return [np.stack([v, zero], -1), np.stack([v * v, zero], -1)]
    if motion == "flapping":
        return [np.stack([zero, np.abs(u)], -1)]
    if motion == "waving":
        return [np.stack([zero, np.sin(k * u)], -1), np.stack([zero, np.cos(k * u)], -1)]
    raise ValueError(f"unknown non-rigid motion {motion!r}; choose one of {', '.join(NON_RIGID)}")


def joint_fit(frames: np.ndarray, canvas: float, motion: str, k: float = math.pi) -> tuple[float, np.ndarray, float]:
    """The joint fit of the similarity residual on the similarity's and ``motion``'s generators:
    (explained share, the motion's coefficients (F, g) in fractions of the side, the rms left
    after the fit as a fraction of the side)."""
    frames = _frames(frames) / canvas
    mean = frames.mean(axis=0)
    left = fit_similarity(mean, frames)[1]
    c = mean - mean.mean(axis=0)
    ones, zeros = np.ones(len(mean)), np.zeros(len(mean))
    similarity = [np.stack([ones, zeros], -1), np.stack([zeros, ones], -1), np.stack([-c[:, 1], c[:, 0]], -1), c]
    own = _generators(motion, *_box(mean), k)
    design = np.stack([g.reshape(-1) for g in similarity + own], axis=1)
    target = left.reshape(len(frames), -1).T
    coef = np.linalg.lstsq(design, target, rcond=None)[0]
    after = target - design @ coef
    energy = float(np.sum(target * target))
    explained = 1.0 - float(np.sum(after * after)) / energy if energy > 0 else 0.0
    rms = math.sqrt(float(np.sum(after * after)) / (len(frames) * len(mean)))
    return explained, coef[len(similarity) :].T, rms


def swaying(frames: np.ndarray, canvas: float) -> float | None:
    """The explained share when the top's offset from the base returns with range >= 0.03, else None."""
    explained, coef, _ = joint_fit(frames, canvas, "swaying")
    return explained if returns(coef.sum(axis=1), SWAY) else None


def flapping(frames: np.ndarray, canvas: float) -> float | None:
    """The explained share when the ``(0, |u|)`` coefficient returns with range >= 0.03, else None."""
    explained, coef, _ = joint_fit(frames, canvas, "flapping")
    return explained if returns(coef[:, 0], FLAP) else None


def travels(coef: np.ndarray) -> bool:
    """Whether a wave's (F, 2) sin / cos coefficients travel: the unwrapped phase moves one way on
    >= 80 % of the steps and by >= pi / 2 in all, at a mean amplitude >= 0.02."""
    steps = np.diff(np.unwrap(np.arctan2(coef[:, 1], coef[:, 0])))
    if len(steps) == 0:
        return False
    steady = max(np.sum(steps > STILL_STEP), np.sum(steps < -STILL_STEP)) >= WAVE_STEADY * len(steps)
    amplitude = float(np.mean(np.hypot(coef[:, 0], coef[:, 1])))
    return bool(steady) and abs(float(steps.sum())) >= WAVE_TRAVEL and amplitude >= WAVE


def waving(frames: np.ndarray, canvas: float) -> float | None:
    """The explained share of the better of ``k`` = pi, 2 pi when that wave travels, else None."""
    explained, coef, _ = max((joint_fit(frames, canvas, "waving", k) for k in WAVE_NUMBERS), key=lambda fit: fit[0])
    return explained if travels(coef) else None


NON_RIGID_RULES = {"swaying": swaying, "waving": waving, "flapping": flapping}
PERIODIC_RULES = {"bouncing": bouncing, "wobbling": wobbling, "pulsing": pulsing}


def non_rigid(frames: np.ndarray, canvas: float) -> str | None:
    """The best explained non-rigid motion that explains >= 50 % and meets its condition, or None."""
    shares = {name: rule(frames, canvas) for name, rule in NON_RIGID_RULES.items()}
    named = {name: share for name, share in shares.items() if share is not None and share >= EXPLAINED}
    return max(named, key=named.__getitem__) if named else None


def classify(frames: np.ndarray, canvas: float) -> str:
    """The motion of (F, N, 2) control points on a canvas of side ``canvas``: one of :data:`NAMES`,
    checked in order (non-rigid, bouncing, wobbling, pulsing, rigid)."""
    frames = _frames(frames)
    named = non_rigid(frames, canvas)
    if named is not None:
        return named
    periodic = next((name for name, rule in PERIODIC_RULES.items() if rule(frames, canvas)), None)
    return periodic if periodic is not None else rigid(frames, canvas)


def residual_after(frames: np.ndarray, canvas: float, motion: str) -> float:
    """The rms distance (fraction of the side) left after ``motion``'s own generators: the
    similarity from the mean pose for a rigid or periodic motion, the joint fit with the motion's
    generators (the better wave number for waving) for a non-rigid one."""
    frames = _frames(frames)
    if motion in NON_RIGID:
        ks = WAVE_NUMBERS if motion == "waving" else (math.pi,)
        return min(joint_fit(frames, canvas, motion, k)[2] for k in ks)
    if motion not in RIGID + PERIODIC:
        raise ValueError(f"unknown motion {motion!r}; choose one of {', '.join(NAMES[:-1])}")
    return float(np.sqrt(np.mean(fit_similarity(frames.mean(axis=0), frames)[0].residual_px ** 2))) / canvas
