"""``livesketch bench scene-cost``: how the time per step grows with a scene's animated groups.

With the toy prior on the CPU: a single sketch (the cat) as before; one, two and three groups of a
scene (cat, cat + fish side by side at half size, cat + fish + bird at a third each) each told a
motion, their views batched into one prior call; the same with one prior call per view (the prior
without its batched method); two groups plus the scene view. Each figure is CPU milliseconds per
step (process time, so other jobs on the machine do not count), from a run of 2 steps and a run of
``--steps`` steps: ``(t_N - t_2) / (N - 2)``, set-up and exports cancelled out.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from importlib import resources
from pathlib import Path


class OneCallPerView:
    """A prior without ``sds_loss_batch``: ``batched_sds_loss`` then calls it once per view."""

    def __init__(self, prior: object) -> None:
        self._prior = prior

    def __getattr__(self, name: str):
        if name == "sds_loss_batch":
            raise AttributeError(name)
        return getattr(self._prior, name)


def report(steps: int) -> dict:
    """The milliseconds per step of every run (see the module docstring)."""
    import livesketch
    from livesketch.bench.scenes import compose, concatenate, place
    from livesketch.optim.animate import animate
    from livesketch.optim.config import AnimateConfig
    from livesketch.prior import load_prior

    folder = Path(str(resources.files("livesketch").joinpath("examples")))
    sketch = {n: livesketch.load_svg(folder / f"{n}.svg") for n in ("cat", "fish", "bird")}
    config = AnimateConfig.for_prior("toy", steps=steps)
    prior = load_prior("toy", device=config.device, num_frames=config.frames)
    two = compose(sketch["cat"], sketch["fish"], ("cat", "fish"))
    three = concatenate(
        [place(sketch[n], c, fill=0.3) for n, c in (("cat", 1 / 6), ("fish", 0.5), ("bird", 5 / 6))],
        ["cat", "fish", "bird"],
    )

    def prompts(names: tuple[str, ...]) -> dict[str, str]:
        return {n: f"A {n} moving to the left." for n in names}

    def per_step(scene, prompt, groups, scorer=prior, **settings) -> float:
        spent = []
        for count in (2, steps):
            run = dataclasses.replace(config, steps=count, **settings)
            start = time.process_time()
            animate(scene, prompt, groups=groups, prior=scorer, config=run)
            spent.append(time.process_time() - start)
        return round(1000.0 * (spent[1] - spent[0]) / (steps - 2), 1)

    runs = {
        "single_sketch": per_step(sketch["cat"], "A cat moving to the left.", None),
        "one_group": per_step(two, None, prompts(("cat",))),
        "two_groups_batched": per_step(two, None, prompts(("cat", "fish"))),
        "two_groups_one_call_per_view": per_step(two, None, prompts(("cat", "fish")), OneCallPerView(prior)),
        "three_groups_batched": per_step(three, None, prompts(("cat", "fish", "bird"))),
        "three_groups_one_call_per_view": per_step(
            three, None, prompts(("cat", "fish", "bird")), OneCallPerView(prior)
        ),
        "two_groups_and_scene_view": per_step(two, "A cat and a fish.", prompts(("cat", "fish")), scene_weight=1.0),
    }
    return {"bench": "scene-cost", "prior": "toy", "device": config.device, "steps": steps, "ms_per_step": runs}


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench scene-cost``."""
    p = subparsers.add_parser("scene-cost", help="CPU time per step against the number of a scene's groups")
    p.add_argument(
        "--steps", type=int, default=12, help="steps of the longer run of each case, at least 3 (default 12)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the report as one JSON line."""
    from livesketch.errors import AnimationError

    if args.steps < 3:
        raise AnimationError("--steps must be at least 3 (the time per step is taken between 2 and N steps)")
    print(json.dumps(report(args.steps)))
    return 0
