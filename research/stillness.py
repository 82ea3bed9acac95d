"""``python -m research.stillness``: does "staying still" pull a sketch back when it drifts?

``bench follow`` counts a still prompt as followed when the clip's first-to-last transform stays
under a third of every motion threshold. When one drifts, the cause is either the optimisation
(noisy steps wandering where the score is flat) or the prior (a score that pushes the wrong way).
This asks the prior, through the whole scoring chain (rasterizer at the recommended size, VAE
encoder, UNet with the recommended global guidance and timesteps): for each sketch of a folder and
"A {subject} staying still.", the descent direction of the SDS loss with respect to four motions
of the clip, each linear in time about the middle frame (the parametrisation of ``bench
vocabulary``'s SDS probe: x and y shifts in fractions of the canvas over the clip, log scale,
angle in radians, clockwise on screen), at three poses:

* ``still``: the drawing held still. Ideally zero; a clear mean is a push the prompt does not ask.
* ``grown``: the clip growing 10 % first to last frame. A restoring score has a negative log scale.
* ``moved``: the clip moving 10 % of the side to the left. A restoring score has a positive x.

Each entry is the mean and the standard deviation over ``draws`` draws of timestep and noise. A
restoring mean small against its spread means single steps mostly wander: Adam normalises them,
so the field random-walks in that direction.

One JSON line: per sketch and pose, ``mean`` and ``sd`` of [x, y, log scale, angle].
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from research import run_study

#: pose -> the motion of the clip the score is taken at ([x, y, log scale, angle] per unit of time)
POSES = {"still": (0.0, 0.0, 0.0, 0.0), "grown": (0.0, 0.0, math.log(1.1), 0.0), "moved": (-0.1, 0.0, 0.0, 0.0)}


def moved_points(points, params, frames: int, canvas: float):
    """(frames, N, 2) points: ``points`` (N, 2) moved by ``params`` ([x, y, log scale, angle]),
    each linear in time from -1/2 at the first frame to +1/2 at the last, about the points' mean."""
    import torch

    u = (torch.arange(frames, dtype=torch.float32) / (frames - 1) - 0.5)[:, None]
    centre = points.mean(0)
    angle, q = params[3] * u, points[None] - centre
    turned = torch.stack(
        [
            torch.cos(angle) * q[..., 0] - torch.sin(angle) * q[..., 1],
            torch.sin(angle) * q[..., 0] + torch.cos(angle) * q[..., 1],
        ],
        -1,
    )
    shift = torch.cat([params[0] * u, params[1] * u], -1)[:, None] * canvas
    return centre + turned * torch.exp(params[2] * u)[..., None] + shift


def descents(model, render, points, frames: int, canvas: float, prompt, start, guidance: float, draws: int, seed: int):
    """(draws, 4) descent directions of the SDS loss (``draws`` draws of timestep and noise from
    ``seed``) with respect to the clip's motion [x, y, log scale, angle] (``moved_points``) at
    ``start``."""
    import torch

    gen = torch.Generator().manual_seed(seed)
    out = []
    for _ in range(draws):
        params = torch.tensor(start, dtype=torch.float32, requires_grad=True)
        model.sds_loss(render(moved_points(points, params, frames, canvas)), prompt, guidance, gen).backward()
        out.append(-params.grad)
    return torch.stack(out)


def stillness(prior: str, sketches: list[Path], draws: int = 24, seed: int = 0) -> dict:
    """Per sketch (file name) and pose: the mean and spread of the still prompt's SDS descent."""
    import torch

    import livesketch
    from livesketch.bench.follow import subject
    from livesketch.prior import load_prior
    from livesketch.prior.recommended import recommended
    from livesketch.prior.toy.world import MOTIONS, WorldConfig
    from livesketch.raster import Rasterizer

    frames, settings = WorldConfig().frames, recommended(prior)["animate"]
    model = load_prior(prior, device="cpu", num_frames=frames)
    out = {}
    for path in sketches:
        sketch = livesketch.load_svg(str(path))
        points = torch.as_tensor(sketch.points, dtype=torch.float32)
        render = Rasterizer(sketch, size=settings.get("size", 64))
        prompt = model.encode_prompt(f"A {subject(path)} {MOTIONS['still']}.")
        row = {}
        for pose, start in POSES.items():
            d = descents(
                model,
                render,
                points,
                frames,
                float(sketch.canvas),
                prompt,
                start,
                settings.get("guidance_global", 40.0),
                draws,
                seed,
            )
            row[pose] = {"mean": [round(float(v), 1) for v in d.mean(0)], "sd": [round(float(v), 1) for v in d.std(0)]}
        out[path.name] = row
    return out


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``stillness`` study."""
    p = subparsers.add_parser(
        "stillness", help="does the still prompt's score pull a drifting sketch back (SDS descent per sketch)?"
    )
    p.add_argument("--prior", default="toy", help="toy (default) or a folder written by `livesketch prior train-toy`")
    p.add_argument(
        "--sketches",
        type=Path,
        default=None,
        help="folder of SVG sketches (default: the paper's 20 when present, else the examples)",
    )
    p.add_argument("--only", default=None, help="comma-separated file names within the folder (default: all)")
    p.add_argument("--draws", type=int, default=24, help="draws of timestep and noise per pose (default 24)")
    p.add_argument("--threads", type=int, default=None, help="torch CPU threads (default torch's)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the benchmark and print one JSON line."""
    from livesketch.bench.follow import default_folder
    from livesketch.errors import AnimationError

    folder = args.sketches or default_folder()
    sketches = sorted(folder.glob("*.svg"))
    if args.only:
        wanted = [name.strip() for name in args.only.split(",")]
        missing = [name for name in wanted if not (folder / name).is_file()]
        if missing:
            raise AnimationError(f"no sketch {missing[0]!r} in {folder}; name .svg files of that folder")
        sketches = [folder / name for name in wanted]
    if not sketches:
        raise AnimationError(f"no .svg sketches in {folder}; pass --sketches DIR")
    if args.threads is not None:
        import torch

        torch.set_num_threads(args.threads)
    report = stillness(args.prior, sketches, draws=args.draws)
    print(
        json.dumps(
            {
                "bench": "stillness",
                "prior": args.prior,
                "draws": args.draws,
                "order": ["x", "y", "log_scale", "angle"],
                "poses": list(POSES),
                "sketches": report,
            }
        )
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m research.stillness [options]``."""
    return run_study("stillness", register, argv)


if __name__ == "__main__":
    sys.exit(main())
