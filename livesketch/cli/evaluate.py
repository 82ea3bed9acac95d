"""``livesketch eval ANIMATION.svg|OUT_DIR...`` and ``livesketch eval --suite paper``.

Prints a table (or ``--json``) of the weight-free motion metrics (the named motion among them, one
of the fifteen of :mod:`livesketch.metrics.motion_classes`) and the paper's CLIP / X-CLIP
metrics, each animation with its still baseline. When a model cannot be had (offline, not cached)
the weight-free metrics still print, its columns stay empty (null), and one line on stderr names
the model and how to point at a folder; the exit status is then 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from livesketch.errors import AnimationError, LiveSketchError

SUITES = ("paper",)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``eval``."""
    from livesketch.metrics.semantic import DEFAULT_CLIP, DEFAULT_XCLIP
    from livesketch.optim.recipes import RECIPES

    p = subparsers.add_parser("eval", help="measure animations: motion metrics, CLIP consistency, X-CLIP alignment")
    p.add_argument("inputs", nargs="*", type=Path, metavar="ANIMATION", help="animated SVGs or animate/fit OUT_DIRs")
    p.add_argument("--prompt", default=None, help="the prompt X-CLIP scores against (default: run.json's)")
    p.add_argument("--clip", default=DEFAULT_CLIP, help=f"CLIP model id or local folder (default {DEFAULT_CLIP})")
    p.add_argument("--xclip", default=DEFAULT_XCLIP, help=f"X-CLIP model id or local folder (default {DEFAULT_XCLIP})")
    p.add_argument("--no-models", action="store_true", help="only the weight-free motion metrics")
    p.add_argument(
        "--device", choices=("auto", "cpu", "cuda"), default="auto", help="where the models run (default auto)"
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of the table")
    p.add_argument("--plot", action="store_true", help="write motion.svg and onion.svg beside each animation")
    suite = p.add_argument_group("suite", "animate and evaluate a whole benchmark")
    suite.add_argument("--suite", choices=SUITES, default=None, help="run the paper's protocol over its sketches")
    suite.add_argument(
        "--sketches",
        type=Path,
        default=Path("../shared/sketches/livesketch"),
        help="folder with the sketches and prompts.json",
    )
    suite.add_argument(
        "--only", nargs="+", default=None, metavar="NAME", help="only these sketches (file names without .svg)"
    )
    suite.add_argument(
        "-o", "--out", type=Path, default=None, help="results folder of the suite (required with --suite)"
    )
    suite.add_argument(
        "--prior", default=None, help="prior for the suite's animate runs (default $LIVESKETCH_PRIOR or ModelScope)"
    )
    suite.add_argument(
        "--recipe",
        choices=tuple(RECIPES),
        default="paper",
        help="optimisation recipe of the suite's runs (default paper)",
    )
    suite.add_argument(
        "--steps", type=int, default=None, help="optimisation steps of the suite's runs (default: the recipe's)"
    )
    p.set_defaults(func=run)


def _scorers(args: argparse.Namespace, prompted: bool) -> tuple[object, object, list[str]]:
    """The CLIP and X-CLIP scorers that can be had, and one message per model that cannot.

    X-CLIP is only wanted when some animation has a prompt (``prompted``).
    """
    from livesketch.metrics.semantic import ClipScorer, ModelSpec, XClipScorer, locate

    if args.no_models:
        return None, None, []
    specs = (ModelSpec("CLIP", args.clip, "--clip"), ModelSpec("X-CLIP", args.xclip, "--xclip"))[: 2 if prompted else 1]
    problems, located = [], []
    for spec in specs:  # locate both before loading either, so a missing model fails fast
        try:
            locate(spec)
            located.append(spec)
        except LiveSketchError as exc:
            problems.append(str(exc))
    if not located:
        return None, None, problems
    from livesketch.prior.loading import resolve_device

    device = str(resolve_device(args.device))
    scorers = {}
    for spec, cls in zip(specs, (ClipScorer, XClipScorer)):
        if spec in located:
            try:
                scorers[spec.what] = cls(spec, device)
            except LiveSketchError as exc:
                problems.append(str(exc))
    return scorers.get("CLIP"), scorers.get("X-CLIP"), problems


def _bar(total: int, label: str):
    from tqdm import tqdm

    return tqdm(total=total, desc=label, unit="run", file=sys.stderr, dynamic_ncols=True, disable=total < 2)


def _evaluate_inputs(args: argparse.Namespace, loaded: list, clip, xclip) -> tuple[list[dict], list[str]]:
    from livesketch.metrics import evaluate

    rows = []
    with _bar(len(loaded), "eval") as bar:
        for item in loaded:
            rows.append(evaluate(item.animation, item.prompt, clip=clip, xclip=xclip))
            if args.plot:
                rows[-1]["pictures"] = _plot(item)
            bar.update()
    return rows, [str(item.path) for item in loaded]


def _plot(item) -> dict[str, str]:
    """Write the input's motion.svg and onion.svg beside it; one line when its folder cannot take them."""
    from livesketch.metrics.pictures import write_pictures

    prefix = "" if item.path.is_dir() or item.path.name == "animation.svg" else f"{item.path.stem}."
    try:
        return {k: str(v) for k, v in write_pictures(item.animation, item.folder, prefix).items()}
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise AnimationError(
            f"cannot write the pictures into {item.folder} ({why}); drop --plot or copy the input"
        ) from None


def _run_suite(args: argparse.Namespace, pairs: list, clip, xclip) -> tuple[list[dict], list[str]]:
    from livesketch.metrics.suite import Suite, paper_animate

    suite = Suite(args.out, paper_animate(args.prior, args.steps, args.device, recipe=args.recipe), clip, xclip)
    with _bar(len(pairs), "suite") as bar:
        try:
            results = suite.run(pairs, lambda done: bar.update())
        except OSError as exc:  # -o is a file, a read-only folder, a full disk
            why = exc.strerror or type(exc).__name__
            raise AnimationError(f"cannot write the suite's results into {args.out} ({why}); give another -o") from None
    print(f"wrote {args.out / 'results.json'} and {args.out / 'results.txt'}", file=sys.stderr)
    return list(results["rows"].values()), list(results["rows"])


def _work(args: argparse.Namespace) -> list:
    """What will be evaluated, checked before any model is loaded: the inputs or the suite's sketches."""
    if args.suite is None:
        if not args.inputs:
            raise AnimationError("give at least one animated SVG or OUT_DIR, or --suite paper")
        from livesketch.metrics.runs import read_input

        return [read_input(path, args.prompt) for path in args.inputs]
    if args.inputs:
        raise AnimationError("--suite runs its own sketches; drop the ANIMATION arguments or the --suite")
    if args.out is None:
        raise AnimationError("--suite needs a results folder: add -o DIR (rerun with the same DIR to resume)")
    from livesketch.metrics.suite import paper_sketches

    return paper_sketches(args.sketches, args.only)


def run(args: argparse.Namespace) -> int:
    """Evaluate, print, and exit 2 when a model was missing."""
    from livesketch.metrics import mean_and_stderr, named
    from livesketch.metrics.table import format_table

    work = _work(args)
    clip, xclip, problems = _scorers(args, args.suite is not None or any(item.prompt for item in work))
    rows, names = _run_suite(args, work, clip, xclip) if args.suite else _evaluate_inputs(args, work, clip, xclip)
    if args.json:
        mean, stderr = mean_and_stderr(rows)
        print(
            json.dumps(
                rows[0] if len(rows) == 1 else {"rows": rows, "mean": mean, "stderr": stderr, "count": len(rows)}
            )
        )
    else:
        print(format_table(rows, names))
        for name, row in zip(names, rows):
            print(f"{name}: {named(row) + '; ' if 'motion' in row else ''}{row['summary']}")
            for group in row.get("groups", []):
                print(f"{name} group {group['id']}: {named(group)}; {group['summary']}")
    if problems:
        print(f"livesketch: error: {'; '.join(problems)}", file=sys.stderr)
        return 2
    return 0
