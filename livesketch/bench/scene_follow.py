"""``livesketch bench follow --scenes``: does each object of a scene move the way its own prompt says?

Scenes are two sketches side by side at about half size (:func:`livesketch.bench.scenes.compose`),
each in its own ``<g id>`` group, written as an SVG and loaded back as a user's file is. Sketches
pair up in order (the first with the second, the third with the fourth...). Every scene is
animated once per motion ``m`` of the list: the left object is told ``m``, the right one the
motion after ``m`` in the list (so the two always differ and every motion is asked of both
sides), each as "A {subject} {phrase}." with no scene prompt. Each group's motion is measured from
its own paths in the written ``animation.svg`` with the single-sketch classifier
(:func:`livesketch.bench.follow.measure` on the group's points), so the thresholds are the same.

Reported: the share of groups whose motion is right; *cross-talk*: for every group told "staying
still" while the other moves, how far it moves (its first-to-last translation, % of the side, its
turn and its size change; the translation along its larger axis, as the classifier reads it), mean
and worst, against a third of the thresholds (what "still" means
for a single sketch); *swaps*: how often both groups do each other's motion.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from livesketch.bench.follow import commit, inputs, measure, motion_phrases, overrides, subject
from livesketch.metrics.motion_classes import ROTATION_DEG, SCALE, TRANSLATION

#: a still group may move at most this share of each motion threshold (as for single sketches)
STILL_SHARE = 1.0 / 3.0


def pairs(paths: list[Path]) -> list[tuple[Path, Path]]:
    """The sketches paired in order: (first, second), (third, fourth)... (an odd last one is left out)."""
    return [(paths[k], paths[k + 1]) for k in range(0, len(paths) - 1, 2)]


def scene_prompts(left: Path, right: Path, ml: str, mr: str, phrases: dict[str, str]) -> tuple[str, str, str]:
    """The left and right groups' prompts and the scene's (for a scene-level term)."""
    a, b = subject(left), subject(right)
    return (
        f"A {a} {phrases[ml]}.",
        f"A {b} {phrases[mr]}.",
        f"A {a} {phrases[ml]} and a {b} {phrases[mr]}.",
    )


def follow_scenes(
    sketches: list[Path],
    motions: list[str],
    *,
    prior: str = "toy",
    overrides: dict | None = None,
    out_dir: Path | None = None,
    progress: bool = False,
) -> dict:
    """Animate every scene x motion with the prior, measure each group from its own paths; the report."""
    from tqdm import tqdm

    import livesketch
    from livesketch.bench.scenes import compose
    from livesketch.optim.animate import animate
    from livesketch.optim.config import AnimateConfig
    from livesketch.prior import load_prior

    phrases = motion_phrases(prior)
    config = AnimateConfig.for_prior(prior, **(overrides or {}))
    loaded = load_prior(prior, device=config.device, num_frames=config.frames)
    scene_term = config.scene_weight > 0
    results, times = [], []
    jobs = [(a, b, m, motions[(k + 1) % len(motions)]) for a, b in pairs(sketches) for k, m in enumerate(motions)]
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(out_dir) if out_dir is not None else Path(tmp)
        for left, right, ml, mr in tqdm(jobs, desc="scenes", unit="animation", disable=not progress):
            names = (f"{subject(left)}-left", f"{subject(right)}-right")
            scene = compose(livesketch.load_svg(left), livesketch.load_svg(right), names)
            folder = root / f"{left.stem}+{right.stem}" / f"{ml}+{mr}"
            folder.mkdir(parents=True, exist_ok=True)
            svg = folder / "scene.svg"
            svg.write_text(livesketch.static_animation(scene, 1).frame_svg(0), encoding="utf-8")
            pl, pr, ps = scene_prompts(left, right, ml, mr, phrases)
            start = time.perf_counter()
            animation = animate(
                svg, ps if scene_term else None, groups={names[0]: pl, names[1]: pr}, prior=loaded, config=config
            )
            times.append(time.perf_counter() - start)
            written = livesketch.load_animation(animation.write_svg(folder / "animation.svg"))
            row = {"scene": f"{left.name}+{right.name}", "groups": []}
            for (name, strokes), told in zip(written.sketch.groups(), (ml, mr)):
                idx = written.sketch.point_index(strokes)
                got = measure(written.frames[:, idx], float(written.sketch.canvas))
                row["groups"].append(
                    {
                        "id": name,
                        "prompt": told,
                        "measured": got.motion,
                        "translation_pct": got.translation_pct,
                        "rotation_deg": got.rotation_deg,
                        "scale": got.scale,
                    }
                )
            results.append(row)
    return {
        "bench": "follow-scenes",
        "prior": prior,
        "scenes": len(pairs(sketches)),
        **summarise(results, motions),
        "mean_s_per_animation": round(float(np.mean(times)), 2) if times else None,
        "scoring": {
            "group_view": config.group_view,
            "group_crop": config.group_crop,
            "scene_weight": config.scene_weight,
        },
        "steps": config.steps,
        "results": results,
    }


def summarise(results: list[dict], motions: list[str]) -> dict:
    """The figures of per-scene ``results`` (each ``{"groups": [left, right]}``, a group with its
    ``prompt``, ``measured``, ``translation_pct``, ``rotation_deg`` and ``scale``): accuracy per
    group and per motion, cross-talk of the still groups, swaps."""
    groups = [g for r in results for g in r["groups"]]
    right = sum(g["measured"] == g["prompt"] for g in groups)
    still = [g for r in results for g in r["groups"] if g["prompt"] == "still"]
    share = {
        "translation_pct": [float(np.max(np.abs(g["translation_pct"]))) for g in still],
        "rotation_deg": [abs(g["rotation_deg"]) for g in still],
        "scale_change_pct": [abs(g["scale"] - 1.0) * 100.0 for g in still],
    }
    bounds = {
        "translation_pct": 100.0 * TRANSLATION * STILL_SHARE,
        "rotation_deg": ROTATION_DEG * STILL_SHARE,
        "scale_change_pct": 100.0 * SCALE * STILL_SHARE,
    }
    swaps = sum(
        r["groups"][0]["measured"] == r["groups"][1]["prompt"]
        and r["groups"][1]["measured"] == r["groups"][0]["prompt"]
        for r in results
    )
    return {
        "motions": motions,
        "animations": len(results),
        "groups": len(groups),
        "accuracy": round(right / max(1, len(groups)), 4),
        "per_motion": {
            m: round(
                sum(g["measured"] == m for g in groups if g["prompt"] == m)
                / max(1, sum(g["prompt"] == m for g in groups)),
                3,
            )
            for m in motions
        },
        "cross_talk": {
            "still_groups": len(still),
            "named_still": sum(g["measured"] == "still" for g in still),
            **{
                key: {
                    "mean": round(float(np.mean(v)), 3) if v else None,
                    "worst": round(float(np.max(v)), 3) if v else None,
                    "bound": round(bounds[key], 3),
                }
                for key, v in share.items()
            },
        },
        "swaps": swaps,
    }


def run(args: argparse.Namespace) -> int:
    """``bench follow --scenes``: run the scenes and print one JSON line."""
    from livesketch.errors import AnimationError

    if args.merge or args.summary is not None:
        raise AnimationError("--merge and --summary make a single-sketch prior's follow.json; drop them with --scenes")
    sets, motions = inputs(args)
    sketches = [path for _, found in sets for path in found]
    if len(sketches) < 2:
        raise AnimationError("--scenes pairs the sketches up; give at least two")
    ran = commit()
    report = follow_scenes(
        sketches, motions, prior=args.prior, overrides=overrides(args), out_dir=args.out, progress=True
    )
    report |= {
        "command": shlex.join(["livesketch", *sys.argv[1:]]),
        "commit": ran,
        "sets": [{"folder": str(folder), "sketches": [p.name for p in found]} for folder, found in sets],
    }
    if not args.results:
        report.pop("results")
    print(json.dumps(report))
    return 0
