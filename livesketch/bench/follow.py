"""``livesketch bench follow``: does the sketch move the way the prompt says?

For every sketch of a folder and every motion of the toy prior's vocabulary, animate with the toy
prior (its recommended settings) and name the motion from the written ``animation.svg``'s control
points alone with the fifteen rules of :func:`livesketch.metrics.motion_classes.classify`: the
non-rigid motions (swaying, waving, flapping: what a similarity per frame leaves, fitted on each
motion's generators), then the periodic ones (bouncing, wobbling, pulsing: a similarity track
that goes and comes back), then the nine rigid ones (the similarity from the first frame to the
last: a centroid move >= 10 % of the side, a turn >= 15 degrees, a scale change >= 15 %, still
below a third of all three); anything else is ``unclear``. Printed as one JSON line: accuracy (and
per kind: rigid, periodic, non-rigid), the confusion table (prompted -> measured -> count), mean
time per animation, what the still prompt did, the mean similarity-fit residual from frame 0 as %
of the canvas side, the *look* (``look_pct``: the rms residual left after the prompted motion's
own generators, :func:`livesketch.metrics.motion_classes.residual_after`, % of the side: what the
motion asked for does not explain), and the jitter (mean squared second difference of the point
tracks, px^2 on the 256 canvas).

The residual from frame 0 does not see a sketch distorted the same way in every frame (squashed
flat, sheared, stretched: a global affine that does not change over the clip is no motion). So
the *look* is measured against the input too: ``input_residual_pct``, the mean over frames of the
similarity-fit residual from the input sketch's control points to the frame's, % of the side. A
sketch that only moves, turns and scales uniformly keeps it near 0.

Nor does it see the drawing shrunk, grown or turned as a whole in every frame: that is a
similarity, and no motion either. So the first frame's pose is measured against the input too:
``start_size_pct`` (how far frame 0's size is from the input's, ``|scale - 1|`` in %),
``start_turn_deg`` and ``start_shift_pct`` (its turn and centroid move, % of the side), each
reported as the mean over animations. An animation that starts from the drawing as drawn keeps
all three near 0.

Whether the motion stays in view (:mod:`livesketch.metrics.in_view`): per pair, the distance the
clip travels (``distance_pct``: the first-to-last translation's length, % of the side), its size
change (``size_change_pct``: ``100 (scale - 1)`` of the same transform), the worst frame's share of
ink outside the canvas (``ink_outside_pct``; ink is the stroke-band proxy of ``in_view``, taken from
the written animation's strokes and widths) and the input sketch's margin along the prompted
motion's path (``margin_pct``: ahead and behind, :func:`livesketch.metrics.in_view.margin_pct`).
Summarised as the median distance over translation pairs, the worst ink outside over pairs with
at least ``ROOM_PCT`` of margin, and the size change over translation and rotation pairs.
``--summary FILE`` writes the figures per motion as JSON (:func:`summary`), the file a prior
ships as ``follow.json`` (:mod:`livesketch.prior.claims`).
"""

from __future__ import annotations

import argparse
import json
import re
import shlex
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from livesketch.cli.flags import add_field_flags, field_settings
from livesketch.metrics.motion_classes import NON_RIGID, PERIODIC, RIGID, classify, residual_after

if TYPE_CHECKING:
    from livesketch.sketch import Sketch

SHARED_SKETCHES = Path("../shared/sketches/livesketch")
#: the measures taken against the input sketch (``Measured`` fields) -> decimals they are reported to
FROM_INPUT = {"input_residual_pct": 3, "start_size_pct": 2, "start_turn_deg": 2, "start_shift_pct": 2}
#: the margin (% of the side toward the edge of motion) from which no frame should leave the canvas
ROOM_PCT = 20.0
TRANSLATIONS = ("left", "right", "up", "down")
ROTATIONS = ("clockwise", "counterclockwise")


@dataclass(frozen=True)
class Measured:
    """What one animation did, measured from its control points."""

    motion: str
    translation_pct: tuple[float, float]
    rotation_deg: float
    scale: float
    residual_pct: float
    jitter: float
    input_residual_pct: float | None = None
    start_size_pct: float | None = None
    start_turn_deg: float | None = None
    start_shift_pct: float | None = None
    ink_outside_pct: float | None = None
    look_pct: float | None = None

    @property
    def distance_pct(self) -> float:
        """How far the clip travels, first to last frame, % of the side."""
        return float(np.hypot(*self.translation_pct))

    @property
    def size_change_pct(self) -> float:
        """The first-to-last size change, %."""
        return (self.scale - 1.0) * 100.0


def measure(
    frames: np.ndarray,
    canvas: float,
    input_points: np.ndarray | None = None,
    sketch: Sketch | None = None,
    prompted: str | None = None,
) -> Measured:
    """Classify (F, N, 2) control points and measure their distortion and jitter (and, given the
    input sketch's (N, 2) points, the ``FROM_INPUT`` measures: the distortion from the input and
    the first frame's size, turn and shift against it; given the strokes, the worst frame's ink
    outside the canvas; given the prompted motion, the look: the residual its generators leave)."""
    from livesketch.metrics import similarity_to_first
    from livesketch.metrics.in_view import ink_outside

    sim = similarity_to_first(frames)
    start = {}
    if input_points is not None:
        fit = similarity_to_first(np.concatenate([np.asarray(input_points, dtype=np.float64)[None], frames]))
        start = {
            "input_residual_pct": float(np.mean(fit.residual_px[1:])) / canvas * 100.0,
            "start_size_pct": abs(float(fit.scale[1]) - 1.0) * 100.0,
            "start_turn_deg": abs(float(fit.rotation_deg[1])),
            "start_shift_pct": float(np.hypot(*fit.translation[1])) / canvas * 100.0,
        }
    if sketch is not None:
        start["ink_outside_pct"] = float(np.max(ink_outside(sketch, frames))) * 100.0
    if prompted is not None:
        start["look_pct"] = residual_after(frames, canvas, prompted) * 100.0
    dx, dy = sim.translation[-1]
    second = frames[2:] - 2 * frames[1:-1] + frames[:-2] if len(frames) > 2 else np.zeros((1, 1, 2))
    jitter = float(np.mean(np.sum(second**2, axis=-1))) * (256.0 / canvas) ** 2
    return Measured(
        motion=classify(frames, canvas),
        translation_pct=(round(100 * dx / canvas, 2), round(100 * dy / canvas, 2)),
        rotation_deg=round(float(sim.rotation_deg[-1]), 2),
        scale=round(float(sim.scale[-1]), 4),
        residual_pct=float(np.mean(sim.residual_px)) / canvas * 100.0,
        jitter=jitter,
        **start,
    )


def measure_svg(path: Path, input_points: np.ndarray | None = None, prompted: str | None = None) -> Measured:
    """Measure an animated SVG written by ``animate`` (its keyframes; the input sketch's points
    for the ``FROM_INPUT`` measures; the prompted motion for the look)."""
    from livesketch.animation import load_animation

    animation = load_animation(path)
    frames = np.asarray(animation.frames)
    return measure(frames, float(animation.sketch.canvas), input_points, animation.sketch, prompted)


def motion_phrases(prior: str) -> dict[str, str]:
    """Motion name -> phrase: the vocabulary ``prior`` declares (a ``train-toy`` folder's, the
    toy prior's), else the shipped toy prior's (a prior that declares none is asked in its words)."""
    from livesketch.prior.toy import vocabulary as toy_vocabulary
    from livesketch.vocabulary import declared_vocabulary

    return declared_vocabulary(prior) or toy_vocabulary()


def subject(path: Path) -> str:
    """The subject word of a sketch file name: its leading letters (``cat2_16_scaled1`` -> cat)."""
    match = re.match(r"[A-Za-z]+", path.stem)
    return match.group(0).lower() if match else "sketch"


def default_folder() -> Path:
    """The paper's 20 sketches when present (the team's checkout), else the package examples."""
    if SHARED_SKETCHES.is_dir():
        return SHARED_SKETCHES
    from importlib import resources

    return Path(str(resources.files("livesketch").joinpath("examples")))


def shard_pairs(sketches: list[Path], motions: list[str], shard: tuple[int, int] = (1, 1)) -> list[tuple[Path, str]]:
    """The (sketch, motion) pairs shard ``(k, n)`` animates: those whose sketch and motion indices
    sum to k - 1 modulo n, so the n shards together animate every pair once, and each takes every
    motion (on different sketches) whenever there are at least n sketches."""
    k, n = shard
    return [(s, m) for i, s in enumerate(sketches) for j, m in enumerate(motions) if (i + j) % n == k - 1]


def follow(
    sketches: list[Path],
    motions: list[str],
    *,
    prior: str = "toy",
    overrides: dict | None = None,
    out_dir: Path | None = None,
    progress: bool = False,
    shard: tuple[int, int] = (1, 1),
) -> dict:
    """Animate every (sketch, motion) pair with the prior and classify each result; the report.
    ``shard`` ``(k, n)`` animates only every n-th pair from the k-th (1-based), so n processes or
    machines share a run whose reports ``--merge`` joins."""
    from tqdm import tqdm

    import livesketch
    from livesketch.metrics.in_view import margin_pct
    from livesketch.optim.animate import animate
    from livesketch.optim.config import AnimateConfig
    from livesketch.prior import load_prior

    phrases = motion_phrases(prior)
    config = AnimateConfig.for_prior(prior, **(overrides or {}))
    loaded = load_prior(prior, device=config.device, num_frames=config.frames)
    names = [*phrases, "unclear"]
    confusion = {m: {n: 0 for n in names} for m in motions}
    times, residuals, jitters, results = [], [], [], []
    from_input = {key: [] for key in FROM_INPUT}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(out_dir) if out_dir is not None else Path(tmp)
        pairs = shard_pairs(sketches, motions, shard)
        for path, motion in tqdm(pairs, desc="follow", unit="animation", disable=not progress, dynamic_ncols=True):
            sketch = livesketch.load_svg(path)
            prompt = f"A {subject(path)} {phrases[motion]}."
            start = time.perf_counter()
            animation = animate(sketch, prompt, prior=loaded, config=config)
            times.append(time.perf_counter() - start)
            svg = animation.write_svg(root / path.stem / motion / "animation.svg")
            got = measure_svg(svg, sketch.points, motion)
            margin = margin_pct(sketch, sketch.points, motion)
            confusion[motion][got.motion] += 1
            residuals.append(got.residual_pct)
            for key, values in from_input.items():
                values.append(getattr(got, key))
            jitters.append(got.jitter)
            results.append(
                {
                    "sketch": path.name,
                    "prompt": motion,
                    "measured": got.motion,
                    "translation_pct": got.translation_pct,
                    "rotation_deg": got.rotation_deg,
                    "scale": got.scale,
                    "residual_pct": round(got.residual_pct, 3),
                    **{key: round(getattr(got, key), places) for key, places in FROM_INPUT.items()},
                    "distance_pct": round(got.distance_pct, 2),
                    "size_change_pct": round(got.size_change_pct, 2),
                    "ink_outside_pct": round(got.ink_outside_pct, 2),
                    "look_pct": round(got.look_pct, 3),
                    "margin_pct": round(margin, 2),
                }
            )
    correct = sum(confusion[m][m] for m in motions)
    still = confusion.get("still")
    return {
        "bench": "follow",
        "prior": prior,
        "sketches": len(sketches),
        "motions": motions,
        "pairs": len(results),
        "accuracy": round(correct / max(1, len(results)), 4),
        "per_motion": {m: round(confusion[m][m] / max(1, sum(confusion[m].values())), 3) for m in motions},
        **kinds(results),
        "confusion": {m: {n: c for n, c in row.items() if c} for m, row in confusion.items()},
        "still": {n: c for n, c in still.items() if c} if still is not None else None,
        "mean_s_per_animation": round(float(np.mean(times)), 2) if times else None,
        "residual_pct": round(float(np.mean(residuals)), 3) if residuals else None,
        **{
            key: round(float(np.mean(values)), FROM_INPUT[key]) if values else None
            for key, values in from_input.items()
        },
        "jitter_px2": round(float(np.mean(jitters)), 4) if jitters else None,
        **in_view(results),
        "settings": {
            k: v
            for k, v in vars(config).items()
            if k
            in (
                "recipe",
                "steps",
                "encoder_grad_frames",
                "frames",
                "size",
                "guidance_local",
                "guidance_global",
                "lr_global",
                "local",
                "global_path",
                "net",
                "augment",
                "translation",
                "rotation",
                "scale",
                "shear",
                "uniform_scale",
                "anchor",
            )
        }
        | {"lr_local": config.local_lr()},
        "results": results,
    }


#: the kinds of motion a report is summarised by
KINDS = {"rigid": RIGID, "periodic": PERIODIC, "non_rigid": NON_RIGID}


def kinds(results: list[dict]) -> dict:
    """Per kind of prompted motion (:data:`KINDS`) present in ``results``: the share named right
    and the mean look (% of the side), and the mean look over all pairs."""
    out = {"accuracy_by_kind": {}, "look_pct_by_kind": {}}
    for kind, names in KINDS.items():
        rows = [r for r in results if r["prompt"] in names]
        if rows:
            out["accuracy_by_kind"][kind] = round(sum(r["measured"] == r["prompt"] for r in rows) / len(rows), 4)
            looks = [r["look_pct"] for r in rows if r.get("look_pct") is not None]
            out["look_pct_by_kind"][kind] = round(float(np.mean(looks)), 3) if looks else None
    looks = [r["look_pct"] for r in results if r.get("look_pct") is not None]
    out["look_pct"] = round(float(np.mean(looks)), 3) if looks else None
    return out


def _median(values: list[float]) -> float | None:
    return round(float(np.median(values)), 2) if values else None


def _worst(values: list[float]) -> float | None:
    return round(float(np.max(values)), 2) if values else None


def in_view(results: list[dict]) -> dict:
    """The summaries of the in-view measures over per-pair ``results``: the median distance of the
    translation pairs, the worst ink outside over pairs with ``ROOM_PCT`` of margin or more, and
    the median and worst ``|size change|`` of the translation and rotation pairs."""
    moved = [r for r in results if r["prompt"] in TRANSLATIONS]
    roomy = [r for r in results if r["margin_pct"] >= ROOM_PCT]
    rigid = [abs(r["size_change_pct"]) for r in results if r["prompt"] in TRANSLATIONS + ROTATIONS]
    return {
        "median_translation_pct": _median([r["distance_pct"] for r in moved]),
        "worst_ink_outside_pct": _worst([r["ink_outside_pct"] for r in roomy]),
        "roomy_pairs": len(roomy),
        "size_change_pct": {"median": _median(rigid), "worst": _worst(rigid)},
    }


def summary(report: dict, *, command: str, commit: str | None, sets: list[dict]) -> dict:
    """The machine-readable figures of a run (``--summary``; a prior ships it as ``follow.json``):
    how it was made, and per motion its phrase, pairs, how many were named right, the median
    distance (% of the side), size change (%) and turn (degrees), and the worst ink outside (%)
    over the pairs with ``ROOM_PCT`` of margin. Needs the per-pair ``results``."""
    phrases = motion_phrases(report["prior"])
    motions = {}
    for motion in report["motions"]:
        rows = [r for r in report["results"] if r["prompt"] == motion]
        motions[motion] = {
            "phrase": phrases[motion],
            "pairs": len(rows),
            "right": sum(r["measured"] == motion for r in rows),
            "median_translation_pct": _median([r["distance_pct"] for r in rows]),
            "median_size_change_pct": _median([r["size_change_pct"] for r in rows]),
            "median_turn_deg": _median([r["rotation_deg"] for r in rows]),
            "worst_ink_outside_pct": _worst([r["ink_outside_pct"] for r in rows if r["margin_pct"] >= ROOM_PCT]),
            "mean_look_pct": kinds(rows)["look_pct"],
        }
    overall = {k: report[k] for k in ("pairs", "accuracy", "median_translation_pct", "worst_ink_outside_pct")}
    overall["roomy_pairs"] = report["roomy_pairs"]
    overall |= kinds(report["results"])
    return {
        "bench": "follow",
        "command": command,
        "commit": commit,
        "prior": report["prior"],
        "settings": report["settings"],
        "sets": sets,
        "margin_pct_at_least": ROOM_PCT,
        "motions": motions,
        "overall": overall | {"size_change_pct": report["size_change_pct"]},
    }


def commit() -> str | None:
    """The checkout's commit (``-dirty`` when files differ from it), or None outside a git checkout."""
    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if head.returncode != 0:
        return None
    return head.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench follow``."""
    p = subparsers.add_parser(
        "follow", help="animate every sketch x motion with the toy prior and check the motion follows the prompt"
    )
    p.add_argument(
        "--sketches",
        type=Path,
        nargs="+",
        default=None,
        help="folders of SVG sketches (default: the paper's 20 when present, else the examples)",
    )
    p.add_argument("--limit", type=int, default=None, help="use only the first N sketches of each folder (by name)")
    p.add_argument("--motions", default=None, help="comma-separated motions (default: the prior's whole vocabulary)")
    p.add_argument(
        "--prior",
        default="toy",
        help="the prior (default toy); the motions are the phrases it declares, else the toy prior's",
    )
    p.add_argument("--recipe", default=None, help="optimisation recipe: paper or fast (default paper)")
    p.add_argument("--steps", type=int, default=None, help="optimisation steps (default: the prior's recommended)")
    p.add_argument(
        "--encoder-grad-frames",
        type=int,
        default=None,
        metavar="K",
        help="encoder gradients for K random frames of each SDS evaluation (default: the recipe's)",
    )
    p.add_argument("--seed", type=int, default=None, help="seed of every animation (default the animator's)")
    p.add_argument(
        "--lr-local", type=float, default=None, help="local learning rate (default: the prior's recommended)"
    )
    p.add_argument(
        "--lr-global", type=float, default=None, help="global learning rate (default: the prior's recommended)"
    )
    add_field_flags(p)
    p.add_argument(
        "--affine-global",
        action="store_true",
        help=(
            "the paper's global path: shear (weight 0.1) and separate x / y scales "
            "(ablation; the toy prior's is a similarity)"
        ),
    )
    p.add_argument(
        "--shard",
        type=_shard,
        default=(1, 1),
        metavar="K/N",
        help="animate only every N-th pair from the K-th, for N processes or machines (join them with --merge)",
    )
    p.add_argument(
        "--scenes",
        action="store_true",
        help="scenes of two sketches side by side in <g id> groups, each group its own motion, each measured "
        "from its own paths (livesketch.bench.scene_follow)",
    )
    p.add_argument(
        "--group-view",
        choices=("alone", "context"),
        default=None,
        help="with --scenes: score each group alone or in the scene around it (default alone)",
    )
    p.add_argument(
        "--no-group-crop",
        action="store_true",
        help="with --scenes: score each group on the full canvas, not its window",
    )
    p.add_argument(
        "--scene-weight",
        type=float,
        default=None,
        help="with --scenes: weight of a scene view scored with both groups' motions in one prompt (default 0)",
    )
    p.add_argument("--out", type=Path, default=None, help="keep every animation.svg under this folder")
    p.add_argument("--results", action="store_true", help="include every pair's measurements in the JSON")
    p.add_argument(
        "--summary", type=Path, default=None, help="write the figures per motion as JSON here (a prior's follow.json)"
    )
    p.add_argument(
        "--merge",
        type=Path,
        nargs="+",
        default=None,
        metavar="REPORT",
        help="animate nothing: write the --summary of these reports (kept with --results) as one run",
    )
    p.set_defaults(func=run)


def _shard(text: str) -> tuple[int, int]:
    """``K/N`` with 1 <= K <= N."""
    try:
        k, n = (int(part) for part in text.split("/"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not K/N, e.g. 1/3") from None
    if not 1 <= k <= n:
        raise argparse.ArgumentTypeError(f"{text!r}: K must be from 1 to N, e.g. 1/3")
    return k, n


def overrides(args: argparse.Namespace) -> dict:
    """The ``AnimateConfig`` fields the flags set (the rest stay the prior's recommended)."""
    given = (
        ("recipe", args.recipe),
        ("steps", args.steps),
        ("encoder_grad_frames", args.encoder_grad_frames),
        ("seed", args.seed),
        ("lr_local", args.lr_local),
        ("lr_global", args.lr_global),
    )
    out = {k: v for k, v in given if v is not None} | field_settings(args)
    if args.affine_global:
        out.update(shear=0.1, uniform_scale=False)
    scoring = (("group_view", args.group_view), ("scene_weight", args.scene_weight))
    out |= {k: v for k, v in scoring if v is not None}
    if args.no_group_crop:
        out["group_crop"] = False
    return out


def merge(reports: list[dict]) -> dict:
    """One report of several runs' ``--results`` reports of the same prior and settings (a run
    split over processes or machines): their pairs together, and the summaries over all of them."""
    from livesketch.errors import AnimationError

    first = reports[0]
    for other in reports[1:]:
        if (other.get("prior"), other.get("settings")) != (first.get("prior"), first.get("settings")):
            raise AnimationError("the reports were made with other priors or settings; merge runs of one setting only")
    results = [r for report in reports for r in report["results"]]
    motions = list(dict.fromkeys(m for report in reports for m in report["motions"]))
    right = sum(r["measured"] == r["prompt"] for r in results)
    merged = {"prior": first["prior"], "settings": first["settings"], "motions": motions, "results": results}
    accuracy = {"pairs": len(results), "accuracy": round(right / max(1, len(results)), 4)}
    return merged | accuracy | kinds(results) | in_view(results)


def run_merge(args: argparse.Namespace) -> int:
    """``--merge REPORT...``: write the ``--summary`` of reports kept with ``--results``."""
    from livesketch.errors import AnimationError

    if args.summary is None:
        raise AnimationError("--merge writes a summary; pass --summary FILE")
    reports = []
    for path in args.merge:
        try:
            report = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise AnimationError(
                f"cannot read {path} as a report ({type(exc).__name__}); pass bench follow's JSON"
            ) from None
        if not isinstance(report, dict) or not isinstance(report.get("results"), list):
            raise AnimationError(f"{path} holds no per-pair results; make it with bench follow --results")
        reports.append(report)
    merged = merge(reports)
    command = shlex.join(["livesketch", *sys.argv[1:]])
    sets = list({json.dumps(s, sort_keys=True): s for report in reports for s in report.get("sets", [])}.values())
    made = summary(merged, command=command, commit=commit(), sets=sets)
    made["sources"] = [{"command": r.get("command"), "commit": r.get("commit")} for r in reports]
    args.summary.write_text(json.dumps(made, indent=1) + "\n", encoding="utf-8")
    print(json.dumps({k: v for k, v in merged.items() if k != "results"}))
    return 0


def inputs(args: argparse.Namespace) -> tuple[list[tuple[Path, list[Path]]], list[str]]:
    """The sketch folders with the sketches each gives (``--sketches``, ``--limit``) and the motions (``--motions``)."""
    from livesketch.errors import AnimationError

    sets = []
    for folder in args.sketches or [default_folder()]:
        found = sorted(folder.glob("*.svg"))[: args.limit]
        if not found:
            raise AnimationError(f"no .svg sketches in {folder}; pass --sketches DIR")
        sets.append((folder, found))
    known = motion_phrases(args.prior)
    motions = args.motions.split(",") if args.motions else list(known)
    unknown = [m for m in motions if m not in known]
    if unknown:
        raise AnimationError(f"unknown motion {unknown[0]!r}; choose from {', '.join(known)}")
    return sets, motions


def run(args: argparse.Namespace) -> int:
    """Run the benchmark and print one JSON line (``--scenes`` runs livesketch.bench.scene_follow's instead)."""
    if args.merge:
        return run_merge(args)
    sets, motions = inputs(args)
    sketches = [path for _, found in sets for path in found]
    ran = commit()  # the code that runs: a file changed during the run does not count
    report = follow(
        sketches,
        motions,
        prior=args.prior,
        overrides=overrides(args),
        out_dir=args.out,
        progress=True,
        shard=args.shard,
    )
    report |= {
        "command": shlex.join(["livesketch", *sys.argv[1:]]),
        "commit": ran,
        "sets": [{"folder": str(folder), "sketches": [p.name for p in found]} for folder, found in sets],
    }
    if args.summary is not None:
        made = summary(report, command=report["command"], commit=report["commit"], sets=report["sets"])
        args.summary.write_text(json.dumps(made, indent=1) + "\n", encoding="utf-8")
    if not args.results:
        report.pop("results")
    print(json.dumps(report))
    return 0
