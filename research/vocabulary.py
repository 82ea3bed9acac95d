"""``python -m research.vocabulary``: does a toy-world prior know its motions, before any SDS?

``bench follow`` judges the whole chain; when it fails, this tells whether the prior itself is the
cause. Four measurements; the first three on the prior's own components only (tokenizer, text
encoder, UNet, VAE with its decoder, DDIM), no rasterizer, field or optimiser:

* *Generation*: for every motion, ``samples`` clips drawn by DDIM (``ddim_steps``, classifier-free
  guidance ``guidance``) for "A cat {phrase}.", decoded, and measured by their ink (1 - brightness):
  the ink centroid's move from the first to the last frame (fraction of the side, y down) and the
  ratio of the ink's spread (root mean squared distance to the centroid). A motion is *shown* by a
  sample when that sample moves at least 5 % of the side in the prompted direction (translations)
  or changes its spread by at least 10 % the prompted way (growing / shrinking). Rotation leaves
  both nearly unchanged and is not scored here.
* *Denoising*: on held-out world clips (a seed training never uses), the epsilon loss at fixed
  timesteps with the clip's caption, with the caption of the same motion played backwards ("left"
  for a clip moving right; "still" clips are left out) and with the empty prompt. A prior that
  knows the arrow of time has ``reversed`` clearly above ``right``; one that only knows "something
  moves" has them equal, and its samples move in random directions.
* *Still drawings*: what score distillation asks. Held-out drawings (first frames of world clips)
  are held still over all frames, noised at fixed timesteps, and the conditional x0 estimate
  ``(x_t - sqrt(1 - ab) e_c) / sqrt(ab)`` per caption is decoded and measured like the samples:
  the ink centroid's move first to last frame and the spread ratio. A prior whose score can move a
  still sketch the prompted way moves "left" left and "right" right here.
* *SDS at a still sketch*: through the whole scoring chain (rasterizer at the recommended size,
  VAE encoder, UNet with the recommended guidance and timesteps), the descent direction of the SDS
  loss at the still bird example with respect to four motions of the clip, each growing linearly
  from the middle frame: a shift in x and in y (fractions of the canvas over the clip), log scale
  and angle (radians, clockwise on screen), averaged over ``sds_draws`` draws of timestep and
  noise. A positive entry means score distillation moves the sketch that way.

One JSON line: per motion the mean and spread of the measured move and spread ratio and the share
of samples showing the motion, the three losses per timestep, and per timestep and motion the
still drawings' mean move (dx, dy) and spread ratio, and per motion the four SDS descent
directions.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from research import run_study

#: held-out clips of the denoising measurement are drawn with this seed (training uses seed 0..)
HELD_OUT_SEED = 12345
#: the motion each one becomes when its clip plays backwards
REVERSED = {
    "left": "right",
    "right": "left",
    "up": "down",
    "down": "up",
    "clockwise": "counterclockwise",
    "counterclockwise": "clockwise",
    "growing": "shrinking",
    "shrinking": "growing",
}


def _components(prior: str):
    from transformers import CLIPTokenizer

    from livesketch.prior.architecture import Components
    from livesketch.prior.checkpoint import resolve_checkpoint
    from livesketch.prior.logs import quiet_libraries

    quiet_libraries()
    folder = resolve_checkpoint(prior, prefer_fp16=False).folder
    parts = Components.from_folder(folder)
    tokenizer = CLIPTokenizer.from_pretrained(folder, subfolder="tokenizer")
    return tokenizer, parts.text_encoder.eval(), parts.unet.eval(), parts.vae.eval(), parts.scheduler


def decoded_grey(vae, latents):
    """Grey frames (B, F, H, W) in [0, 1] decoded from scaled latents (B, C, F, h, w)."""
    images = vae.decode((latents / vae.config.scaling_factor).permute(0, 2, 1, 3, 4).flatten(0, 1)).sample
    return ((images.clamp(-1, 1) + 1) / 2).mean(1).reshape(latents.shape[0], latents.shape[2], *images.shape[-2:])


def ink_motion(frames):
    """(dx, dy, spread ratio) per clip of (B, F, H, W) grey frames in [0, 1]: the ink centroid's
    move from the first to the last frame (fraction of the width / height) and its spread ratio."""
    import torch

    ink = (1.0 - frames).clamp(min=0.0)
    h, w = frames.shape[-2:]
    ys, xs = torch.meshgrid(torch.arange(h, dtype=frames.dtype), torch.arange(w, dtype=frames.dtype), indexing="ij")
    mass = ink.sum((-1, -2)).clamp(min=1e-6)
    cx, cy = (ink * xs).sum((-1, -2)) / mass, (ink * ys).sum((-1, -2)) / mass
    spread = ((((xs - cx[..., None, None]) ** 2 + (ys - cy[..., None, None]) ** 2) * ink).sum((-1, -2)) / mass).sqrt()
    return (cx[:, -1] - cx[:, 0]) / w, (cy[:, -1] - cy[:, 0]) / h, spread[:, -1] / spread[:, 0].clamp(min=1e-6)


def shows(motion: str, dx: float, dy: float, ratio: float) -> bool | None:
    """Whether one sample shows ``motion`` (None: not scored here)."""
    checks = {
        "left": dx <= -0.05,
        "right": dx >= 0.05,
        "up": dy <= -0.05,
        "down": dy >= 0.05,
        "growing": ratio >= 1.1,
        "shrinking": ratio <= 1 / 1.1,
        "still": abs(dx) < 0.05 and abs(dy) < 0.05 and 1 / 1.1 < ratio < 1.1,
    }
    return checks.get(motion)


def measure(
    prior: str = "toy",
    samples: int = 6,
    ddim_steps: int = 50,
    guidance: float = 5.0,
    clips: int = 180,
    timesteps: tuple[int, ...] = (500, 800),
    seed: int = 0,
    still_drawings: int = 32,
    sds_draws: int = 16,
) -> dict:
    """The four measurements (module docstring) as a dict."""
    import torch

    from livesketch.prior.toy.world import MOTIONS, RIGID, WorldConfig, caption, render_clips

    tokenizer, text, unet, vae, scheduler = _components(prior)
    scale = vae.config.scaling_factor
    rng = np.random.default_rng(seed)

    def embed(prompts: list[str]) -> torch.Tensor:
        ids = tokenizer(
            prompts, padding="max_length", max_length=tokenizer.model_max_length, truncation=True, return_tensors="pt"
        )
        return text(ids.input_ids)[0]

    world = WorldConfig()
    frames, side = world.frames, unet.config.sample_size
    report: dict = {
        "bench": "vocabulary",
        "prior": prior,
        "samples": samples,
        "ddim_steps": ddim_steps,
        "guidance": guidance,
    }
    generation = {}
    gen = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        empty = embed([""] * samples)
        for motion, phrase in ((m, MOTIONS[m]) for m in RIGID):  # the rigid motions this probe measures
            cond = embed([f"A cat {phrase}."] * samples)
            z = torch.randn((samples, unet.config.in_channels, frames, side, side), generator=gen)
            scheduler.set_timesteps(ddim_steps)
            for t in scheduler.timesteps:
                e_u, e_c = unet(torch.cat([z, z]), t, encoder_hidden_states=torch.cat([empty, cond])).sample.chunk(2)
                z = scheduler.step(e_u + guidance * (e_c - e_u), t, z).prev_sample
            dx, dy, ratio = (v.numpy() for v in ink_motion(decoded_grey(vae, z)))
            shown = [shows(motion, *v) for v in zip(dx.tolist(), dy.tolist(), ratio.tolist())]
            generation[motion] = {
                "dx": [round(float(dx.mean()), 3), round(float(dx.std()), 3)],
                "dy": [round(float(dy.mean()), 3), round(float(dy.std()), 3)],
                "spread_ratio": [round(float(ratio.mean()), 3), round(float(ratio.std()), 3)],
                "shown": None if shown[0] is None else round(sum(shown) / samples, 3),
            }
        report["generation"] = generation

        videos, labels = render_clips(clips, HELD_OUT_SEED, world)
        names = list(world.motions)
        keep = [i for i, label in enumerate(labels) if names[label] in REVERSED]
        x = videos[keep].float() / 127.5 - 1.0
        n = len(keep)
        latents = vae.encode(x.flatten(0, 1)).latent_dist.mean
        latents = latents.reshape(n, frames, *latents.shape[1:]).permute(0, 2, 1, 3, 4) * scale
        prompts = {
            "right": [caption(names[labels[i]], rng) for i in keep],
            "reversed": [caption(REVERSED[names[labels[i]]], rng) for i in keep],
            "empty": [""] * n,
        }
        denoising = {}
        for t in timesteps:
            noise = torch.randn(latents.shape, generator=gen)
            steps = torch.full((n,), t)
            noisy = scheduler.add_noise(latents, noise, steps)
            losses = {}
            for kind, texts in prompts.items():
                err = [
                    (
                        unet(
                            noisy[i : i + 30], steps[i : i + 30], encoder_hidden_states=embed(texts[i : i + 30])
                        ).sample
                        - noise[i : i + 30]
                    )
                    .pow(2)
                    .mean()
                    * len(texts[i : i + 30])
                    for i in range(0, n, 30)
                ]
                losses[kind] = round(float(sum(err) / n), 6)
            denoising[str(t)] = losses
        report["denoising"] = denoising | {"clips": n}
        report["still"] = _still_drawings(embed, unet, vae, scheduler, videos[:still_drawings, 0], timesteps, gen) | {
            "drawings": still_drawings
        }
    report["sds"] = sds_directions(prior, draws=sds_draws) | {
        "draws": sds_draws,
        "order": ["x", "y", "log_scale", "angle"],
    }
    return report


def sds_directions(
    prior: str, draws: int = 16, seed: int = 0, motions: tuple[str, ...] | None = None, subject: str = "bird"
) -> dict:
    """Per motion (default: all): the mean SDS descent direction at the still bird example (module
    docstring) under "A {subject} {motion phrase}." """
    from importlib import resources

    import torch

    import livesketch
    from livesketch.prior import load_prior
    from livesketch.prior.recommended import recommended
    from livesketch.prior.toy.world import MOTIONS, RIGID, WorldConfig
    from livesketch.raster import Rasterizer
    from research.stillness import descents

    frames, settings = WorldConfig().frames, recommended(prior)["animate"]
    model = load_prior(prior, device="cpu", num_frames=frames)
    sketch = livesketch.load_svg(str(resources.files("livesketch").joinpath("examples", "bird.svg")))
    points = torch.as_tensor(sketch.points, dtype=torch.float32)
    canvas = float(sketch.canvas)
    render = Rasterizer(sketch, size=settings.get("size", 64))
    out = {}
    for motion in motions or RIGID:
        prompt = model.encode_prompt(f"A {subject} {MOTIONS[motion]}.")
        d = descents(
            model, render, points, frames, canvas, prompt, (0.0,) * 4, settings.get("guidance_local", 30.0), draws, seed
        )
        out[motion] = [round(float(v), 1) for v in d.mean(0)]
    return out


def _still_drawings(embed, unet, vae, scheduler, firsts, timesteps, gen) -> dict:
    """Per timestep and motion: mean (dx, dy, spread ratio) of the decoded conditional x0 estimate
    of each drawing in ``firsts`` (N, 3, H, W) uint8 held still over the prior's frames."""
    import torch

    from livesketch.prior.toy.world import MOTIONS, RIGID, WorldConfig

    n, frames, scale = len(firsts), WorldConfig().frames, vae.config.scaling_factor
    latents = vae.encode(firsts.float() / 127.5 - 1.0).latent_dist.mean * scale
    held = latents[:, :, None].expand(-1, -1, frames, -1, -1).contiguous()
    out = {}
    for t in timesteps:
        steps = torch.full((n,), t)
        noisy = scheduler.add_noise(held, torch.randn(held.shape, generator=gen), steps)
        ab = scheduler.alphas_cumprod[t]
        row = {}
        for motion, phrase in ((m, MOTIONS[m]) for m in RIGID):
            eps = unet(noisy, steps, encoder_hidden_states=embed([f"A cat {phrase}."] * n)).sample
            x0 = (noisy - (1 - ab).sqrt() * eps) / ab.sqrt()
            dx, dy, ratio = ink_motion(decoded_grey(vae, x0))
            row[motion] = [round(float(dx.mean()), 3), round(float(dy.mean()), 3), round(float(ratio.mean()), 3)]
        out[str(t)] = row
    return out


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``vocabulary`` study."""
    p = subparsers.add_parser(
        "vocabulary", help="does a toy-world prior know its motions (DDIM samples, denoising loss by caption)?"
    )
    p.add_argument("--prior", default="toy", help="toy (default) or a folder written by `livesketch prior train-toy`")
    p.add_argument("--samples", type=int, default=6, help="DDIM samples per motion (default 6)")
    p.add_argument("--guidance", type=float, default=5.0, help="classifier-free guidance of the samples (default 5)")
    p.add_argument("--threads", type=int, default=None, help="torch CPU threads (default torch's)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the benchmark and print one JSON line."""
    import torch

    if args.threads is not None:
        torch.set_num_threads(args.threads)
    print(json.dumps(measure(args.prior, samples=args.samples, guidance=args.guidance)))
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m research.vocabulary [options]``."""
    return run_study("vocabulary", register, argv)


if __name__ == "__main__":
    sys.exit(main())
