"""Train the toy prior on this machine: ``livesketch prior train-toy DIR [--steps N] [--seed S] [--init F]``.

Four stages, each with a progress bar, all seeded:

1. *World*: render ``clips`` procedural clips (``world.render_clips``), uint8, kept in memory.
2. *VAE*: train the small AutoencoderKL on single frames for ``vae_steps`` steps: an ink-weighted
   squared error (white dominates line drawings; errors on ink count ``1 + 10 * ink`` times) plus a
   tiny KL term, as latent diffusion's autoencoders do. Then its ``scaling_factor`` is set to
   1 / std of the latents over the data, so scaled latents have unit variance, as the UNet's noise
   schedule assumes (Stable Diffusion's 0.18215 plays the same role).
3. *Latents*: encode every clip once (posterior mean and std, frame by frame).
4. *UNet + text encoder*: trained jointly from scratch for ``steps`` steps on the epsilon
   objective ``w(t) || eps - unet(sqrt(ab_t) z + sqrt(1 - ab_t) eps, t, text(c)) ||^2``,
   t ~ U{0..999}, ``w(t) = min(1 / ab_t, max_weight)``: the v-prediction loss written in epsilon
   (an error e in epsilon is an error e / sqrt(ab_t) in v). Plain epsilon training all but ignores
   high noise, where an x0 error shows up in epsilon only scaled by sqrt(ab_t / (1 - ab_t)); yet
   that is where the motion is not yet visible in the noisy input and only the text can tell it,
   and where score distillation of a still sketch gets its signal. Measured after 1000 steps of
   plain epsilon training: the caption lowered the loss at t = 900 by 0 %. A fresh posterior sample z per step, a fresh caption per clip (random subject
   word, template and the clip's motion phrase), and the empty prompt for ``uncond_share`` of the
   clips so classifier-free guidance has its unconditional branch. AdamW with a linear warm-up and a
   cosine decay, gradient norm clipped at 1.

The shipped prior is six runs. ``train-toy STAGE1`` with the defaults (plain diffusion training
as above); then ``train-toy STAGE2 --init STAGE1`` (``SECOND``), which loads STAGE1 (its VAE kept),
draws a fresh world and trains the UNet and text encoder on, with two additions. Both answer what
the first stage measurably lacked: it knew scale and stillness, but for translation and rotation the
caption of the opposite direction changed its loss by 0.03 % or less and its prediction for a still
drawing was the same for "left", "right", "up" and "down" to three decimals.

* *Anchored clips* (``anchor_share``): in training a clip's direction of motion is visible in the
  noisy clip itself at every noise level where its position is, so the caption's direction word is
  redundant and the UNet never learns to read it. Score distillation asks something else: the
  motion of a *still* sketch, where only the caption can say which way. So half of the clips are
  shown as one of their frames held still (the noisy input built from that frame repeated) while
  the target stays the moving clip: the epsilon ``eps + sqrt(ab / (1 - ab)) (still - z)`` whose
  x0 is the clip ``z``. The model learns the world's motion of a still drawing given its caption,
  which is what its score is asked for.
* *Text probe* (``text_probe_weight``): a training-only linear classifier of the caption's motion
  on the text encoder's output. Jointly trained, the text encoder had left "left" and "right" 0.007
  apart (mean over the 77 positions the UNet attends to; "growing" and "shrinking": 3.7), a saddle
  neither network leaves alone. With the probe they are apart from the first steps.

Measured on 32 held-out still drawings (the conditional x0 estimate at t = 500, decoded, ink
centroid from the first to the last frame, fraction of the side; README, "The toy prior"): "right"
minus "left" was 0.30 with both additions after 400 steps of stage two, 0.01 with the anchored
share at a quarter, 0.008 with the probe alone (800 steps) and 0.000 with anchored clips alone
(1,000 steps).

The second stage showed translations three times as often as scale, and scale weakened ("growing"
and "shrinking" were followed on 2 and 2 of the paper's first 10 sketches). ``train-toy DIR --init
STAGE2`` (``THIRD``) rebalances on a fresh world at half the learning rate: scale and rotations
three times as often as stillness, translations twice. On the same 10 sketches x growing,
shrinking, still, right: 30 of 40 against the second stage's 22 (growing 4, shrinking 7, still 10,
right 9 of 10); on all 20 x the nine motions 113 of 180 against 88 (scale 21 of 40 against 5,
translations 73 of 80 against 64). Rotation is still not learnt (0 of 40 either way).

Why rotation was not: an anchored clip held a *random* frame, so the model was asked where a
still drawing would be at some unknown moment of a turn; the answers for the drawing at the start,
middle and end of the turn cancel on average. ``train-toy DIR --init STAGE3`` (``FOURTH``) holds
a *middle* frame (``anchor_frame="middle"``): the target is the turn through the drawing, the clip
the field builds around its mean pose (``anchor="mean"``). From the third stage, 1,500 steps with
rotations six times as often as stillness: the SDS descent on the angle at the still bird went
from +9.5 / +6.5 (clockwise / counterclockwise) to +6,140 / -5,417, and bird and cat turned the
prompted way on 4 of 4 rotation prompts (33-45 degrees; 0 of 4 before).

Why "staying still" still drifted on some sketches: every clip started at the drawn pose, so a
middle frame right of the centre was more often halfway through "moving right" than "left", and a
small one through "shrinking". The unconditional score learnt that, and classifier-free guidance
subtracts it: "staying still" pushed an off-centre sketch toward the centre and a small one to grow
(``bench stillness``: the still spaceship of the paper's 20 pushed left at -6,287, its growth
hardly pulled back). ``train-toy DIR --init STAGE4`` (``FIFTH``) draws its world with the clips
passing the drawn pose halfway (``WorldConfig(posed_at="middle")``), 1,000 steps: the spaceship's
push went to +1,815 (spread 3,022) and its pull back from a 10 % growth from -142 to -546, and
runner1's still clip stopped growing.

Why the spaceship still drifted: its subject is its file name, "sapceship", which the toy
tokenizer cuts into 7 tokens where a subject word is one or two. The motion phrase had only ever
stood a few positions in, and further on it was read wrongly: at the still bird "A sapceship moving
to the right." pushed left (SDS descent on x -6,577, "left" -11,965), and so did "A cat cat cat cat
cat cat moving to the right."; named "spaceship", the spaceship followed all four translations. ``train-toy
DIR --init STAGE5`` (``SIXTH``) gives half the captions a subject of one to three words, each a
subject word or 2-10 random letters (``WorldConfig(made_up=0.5)``), 1,000 steps. At the still
bird the SDS descent is then the same under "bird", "sapceship", "small red cat with a hat" and
"cat cat cat cat cat cat" to within a few percent (x under "right" +25,945, +25,367, +25,602 and
+25,604, 8 draws), and the spaceship follows all nine of its prompts (README).

The folder gets the TextToVideoSDPipeline layout (``load_prior`` reads it like ModelScope), the
recommended animation settings (``livesketch.json``), ``training.json`` (settings, stage times,
parameter counts, versions) and the loss curve (``loss.json`` and ``loss.svg``). The checkpoint is
also written every ``save_every`` steps, so a long run can be used while it trains.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from livesketch.errors import PriorError
from livesketch.prior.toy.world import MOTIONS, SUBJECTS, TEMPLATES, WorldConfig, caption, render_clips

#: the settings ``animate`` uses with this prior (written to ``livesketch.json`` next to the weights):
#: 8 frames at its 64 px render size, the paper's guidance, timesteps within the trained range
#: (high noise, where the text matters), the global rate raised for a 100-step run, the global
#: translation's weight at 3 px per unit (with the field's default 1, no translation prompt on bird
#: and cat was classified right; without an anchor 5 was best, with it 3 overshoots less), a global
#: path that can only move, turn and scale (no shear, one scale for x and y) with a local rate of
#: 2e-3: the world's motions are rigid, and with shear and two scales (and 5e-3) the score
#: squashed, slanted or stretched the drawing in every frame (bird and cat x the nine motions: 7.9 %
#: of the side from the input on average, "staying still" 10 % and 24 %; then 1.1 %, the same 14 of
#: 18 followed), and the clip anchored at its mean pose: without it the drawing's size and place
#: drifted in every frame, a common part no frame-to-frame measure sees ("staying still" left the
#: bird 94 % off its size). The mean, not frame 0, because this prior's anchored clips hold a
#: random frame still, so the drawing it was taught sits anywhere in the motion, in the middle on
#: average. Measured by ``bench follow`` (README, "The toy prior").
RECOMMENDED = {
    "animate": {
        "steps": 100,
        "frames": 8,
        "size": 64,
        "guidance_local": 30.0,
        "guidance_global": 40.0,
        "lr_local": 2e-3,
        "lr_global": 1e-2,
        "translation": 3.0,
        "shear": 0.0,
        "uniform_scale": True,
        "anchor": "mean",
    },
    "sds": {"t_min": 400, "t_max": 950},
}


#: the second stage of the shipped prior: a fresh world (seed 1), anchored clips and the text
#: probe, translations and rotations three times as often as scale and stillness.
SECOND = {
    "steps": 2500,
    "seed": 1,
    "clips": 6000,
    "lr": 1e-3,
    "warmup": 50,
    "save_every": 250,
    "anchor_share": 0.5,
    "text_probe_weight": 0.1,
    "motion_weights": {m: 3.0 for m in ("left", "right", "up", "down", "clockwise", "counterclockwise")},
}

#: the third: a fresh world (seed 3) at half the learning rate, scale and rotations three times as
#: often as stillness, translations twice (the second stage had let scale fade).
THIRD = SECOND | {
    "steps": 2000,
    "seed": 3,
    "lr": 5e-4,
    "save_every": 500,
    "motion_weights": {**{m: 2.0 for m in ("left", "right", "up", "down")},
                       **{m: 3.0 for m in ("clockwise", "counterclockwise", "growing", "shrinking")}, "still": 1.0},
}

#: the fourth: a fresh world (seed 4), the anchored clips holding a middle frame (the turn through
#: the drawing, which a random frame averaged away), rotations six times as often as stillness
FOURTH = THIRD | {
    "steps": 1500,
    "seed": 4,
    "anchor_frame": "middle",
    "motion_weights": THIRD["motion_weights"] | {"clockwise": 6.0, "counterclockwise": 6.0},
}

#: the fifth: a fresh world (seed 5) whose clips pass the drawn pose halfway (``WorldConfig.posed_at``),
#: so a middle frame's place and size no longer tell the motion
FIFTH = FOURTH | {"steps": 1000, "seed": 5, "world": WorldConfig(posed_at="middle")}

#: the sixth: a fresh world (seed 6) whose captions' subjects are one to three words for half the
#: clips, made-up ones among them (``WorldConfig.made_up``), so a longer subject does not hide the
#: motion phrase
SIXTH = FIFTH | {"steps": 1000, "seed": 6, "world": WorldConfig(posed_at="middle", made_up=0.5)}

#: the stages after the first, in order: ``train-toy DIR --init FOLDER`` continues FOLDER with the
#: settings of the stage after FOLDER's (``next_stage``), under ``--steps`` / ``--seed`` given explicitly
STAGES = (SECOND, THIRD, FOURTH, FIFTH, SIXTH)


#: the frame an anchored clip holds (``TrainConfig.anchor_frame``)
ANCHOR_FRAMES = ("random", "first", "middle")


@dataclass
class TrainConfig:
    """Everything that determines the trained toy prior.

    Attributes:
        steps: UNet + text-encoder optimisation steps.
        seed: seeds the world, the initial weights and every random draw of training.
        clips: procedural clips rendered for training.
        batch: clips per UNet step.
        lr: peak AdamW learning rate of the UNet and text encoder (warm-up ``warmup`` steps).
        vae_steps, vae_batch, vae_lr: the autoencoder stage (frames per step).
        uncond_share: share of captions replaced by the empty prompt.
        max_weight: cap of the loss weight 1 / ab_t (it reaches ~200 at t = 999).
        t_min: smallest training timestep: the UNet only learns t in [t_min, 1000), where score
            distillation samples (``RECOMMENDED["sds"]``); low noise is never scored.
        save_every: write the checkpoint every this many UNet steps (and at the end).
        text_probe_weight: weight of a training-only linear probe that predicts the caption's
            motion from the text encoder's output (mean over the 77 positions, cross-entropy; the
            probe is not saved). Jointly trained from scratch, the text encoder and the UNet sit
            at a saddle for words they both ignore: the UNet gains nothing from "left" vs
            "right" while their embeddings are alike, and the text encoder gains nothing from
            separating them while the UNet ignores them (measured: after 4,500 steps the reversed
            caption of a translation changed the loss by 0.00 % at t = 500). The probe separates the motion
            words from the start. 0 turns it off.
        anchor_share: share of clips whose noisy input is built from one of their frames held still
            (a random frame, repeated) while the target stays the moving clip: the model is asked
            for the motion of a still drawing, the question score distillation asks of a still
            sketch (module docstring, "Anchored clips"). 0 turns it off.
        anchor_frame: the frame an anchored clip holds (``ANCHOR_FRAMES``): ``random``; ``first``, so
            the target is the motion away from the drawing (matches the field's ``anchor="first"``);
            or ``middle``, the motion through it (matches ``anchor="mean"``, whose mean pose is the
            middle of a steady motion). A random frame leaves the model to guess where in the
            motion the drawing sits, which for a turn blurs the target over the whole range.
        motion_weights: relative frequency of each motion in the UNet batches (motion name ->
            weight; a motion not named keeps weight 1). Empty: all equally often.
        init: a folder written by ``train-toy`` to continue from: its tokenizer, text encoder, UNet
            and VAE (with its scaling factor) are loaded, the VAE stage is skipped, and the UNet
            stage runs ``steps`` more steps on a world drawn with ``seed``.
        world: the procedural world.
    """

    steps: int = 4500
    seed: int = 0
    clips: int = 12000
    batch: int = 8
    lr: float = 2e-3
    warmup: int = 200
    weight_decay: float = 0.01
    vae_steps: int = 300
    vae_batch: int = 64
    vae_lr: float = 2e-3
    kl_weight: float = 1e-6
    uncond_share: float = 0.15
    max_weight: float = 20.0
    t_min: int = 300
    save_every: int = 500
    text_probe_weight: float = 0.0
    anchor_share: float = 0.0
    anchor_frame: str = "random"
    motion_weights: dict[str, float] = field(default_factory=dict)
    init: str | None = None
    world: WorldConfig = field(default_factory=WorldConfig)


def _bar(total: int, desc: str, progress: bool):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="step", disable=not progress, dynamic_ncols=True)


def _corpus() -> list[str]:
    words = " ".join(list(MOTIONS.values()) + list(TEMPLATES)).replace("{subject}", "").replace("{phrase}", "").replace(".", "")
    return words.split() * 20 + list(SUBJECTS)


def _ink_weighted_loss(recon: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    ink = (1.0 - target) / 2.0  # target in [-1, 1]: white 0, black 1
    return ((recon - target).pow(2) * (1.0 + 10.0 * ink.mean(dim=1, keepdim=True))).mean()


def train_vae(vae, clips: torch.Tensor, cfg: TrainConfig, gen: torch.Generator, progress: bool) -> list[float]:
    """Stage 2: fit the autoencoder to frames drawn from ``clips``; returns the loss per step."""
    frames = clips.flatten(0, 1)
    opt = torch.optim.AdamW(vae.parameters(), lr=cfg.vae_lr, weight_decay=0.0)
    vae.train()
    losses = []
    with _bar(cfg.vae_steps, "toy vae", progress) as bar:
        for step in range(cfg.vae_steps):
            for g in opt.param_groups:
                g["lr"] = cfg.vae_lr * 0.5 * (1 + math.cos(math.pi * step / cfg.vae_steps))
            idx = torch.randint(0, len(frames), (cfg.vae_batch,), generator=gen)
            x = frames[idx].float() / 127.5 - 1.0
            posterior = vae.encode(x).latent_dist
            recon = vae.decode(posterior.sample(generator=gen)).sample
            loss = _ink_weighted_loss(recon, x) + cfg.kl_weight * posterior.kl().mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            losses.append(float(loss.detach()))
            bar.update(1)
            bar.set_postfix(loss=f"{losses[-1]:.4f}", refresh=False)
    return losses


@torch.no_grad()
def encode_clips(vae, clips: torch.Tensor, progress: bool, chunk: int = 256) -> tuple[torch.Tensor, torch.Tensor]:
    """Stage 3: posterior mean and std (N, C, F, h, w) of every clip, unscaled."""
    vae.eval()
    n, f = clips.shape[:2]
    frames = clips.flatten(0, 1)
    means, stds = [], []
    with _bar(math.ceil(len(frames) / chunk), "toy latents", progress) as bar:
        for part in frames.split(chunk):
            posterior = vae.encode(part.float() / 127.5 - 1.0).latent_dist
            means.append(posterior.mean)
            stds.append(posterior.std)
            bar.update(1)

    def shape(t: list[torch.Tensor]) -> torch.Tensor:
        x = torch.cat(t)
        return x.reshape(n, f, *x.shape[1:]).permute(0, 2, 1, 3, 4).contiguous()

    return shape(means), shape(stds)


def _anchor(z: torch.Tensor, noise: torch.Tensor, alpha_bar: torch.Tensor, share: float, gen: torch.Generator, held: str = "random"):
    """Anchored clips (see ``TrainConfig.anchor_share``): (start, target) for latents ``z`` (B, C, F, h, w).

    For a share of the clips, ``start`` repeats one frame of ``z`` over all frames: the frame
    ``held`` names (``TrainConfig.anchor_frame``: a random one, frame 0, or a middle one, of the two
    middle frames of an even count the one the random draw's parity picks). The random draw is made
    either way, so the generator's stream, and with it a stage's reproduction, does not depend on
    the choice. The noisy
    input is then ``sqrt(ab) start + sqrt(1 - ab) noise`` and the epsilon whose x0 is the moving
    clip ``z`` is ``noise + sqrt(ab / (1 - ab)) (start - z)``. The others keep ``(z, noise)``.
    """
    b, f = z.shape[0], z.shape[2]
    anchored = torch.rand(b, generator=gen) < share
    frame = torch.randint(0, f, (b,), generator=gen)
    if held == "first":
        frame = torch.zeros_like(frame)
    elif held == "middle":
        frame = (f - 1) // 2 + (frame % 2) * (1 - f % 2)
    still = z[torch.arange(b), :, frame][:, :, None].expand_as(z)
    start = torch.where(anchored[:, None, None, None, None], still, z)
    ratio = (alpha_bar / (1.0 - alpha_bar)).sqrt()[:, None, None, None, None]
    return start, noise + ratio * (start - z)


def _lr_factor(step: int, cfg: TrainConfig) -> float:
    if step < cfg.warmup:
        return (step + 1) / cfg.warmup
    progress = (step - cfg.warmup) / max(1, cfg.steps - cfg.warmup)
    return 0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * progress))


def _loss_svg(losses: list[float], title: str) -> str:
    """A small SVG line plot of a loss curve (log scale), no plotting library needed."""
    w, h, pad = 480, 240, 30
    y = np.log10(np.maximum(np.asarray(losses, dtype=float), 1e-8))
    lo, hi = float(y.min()), float(y.max()) if y.max() > y.min() else float(y.min()) + 1
    xs = pad + (w - 2 * pad) * np.arange(len(y)) / max(1, len(y) - 1)
    ys = h - pad - (h - 2 * pad) * (y - lo) / (hi - lo)
    pts = " ".join(f"{a:.1f},{b:.1f}" for a, b in zip(xs, ys))
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="11">'
        f'<rect width="{w}" height="{h}" fill="white"/><text x="{pad}" y="18">{title} (log10 from {lo:.2f} to {hi:.2f})</text>'
        f'<polyline points="{pts}" fill="none" stroke="black" stroke-width="1"/></svg>\n'
    )


def _smooth(values: list[float], every: int) -> list[float]:
    return [round(float(np.mean(values[i : i + every])), 6) for i in range(0, len(values), every)]


def _record(folder: Path) -> dict:
    """The ``training.json`` of a folder written by ``train-toy``."""
    path = Path(folder) / "training.json"
    if not path.is_file():
        raise PriorError(f"{folder} is not a folder written by `livesketch prior train-toy` (no training.json); pass one to --init")
    return json.loads(path.read_text(encoding="utf-8"))


def next_stage(folder: str | Path) -> dict:
    """The ``TrainConfig`` settings of the shipped prior's stage after the one ``folder`` holds (a
    first stage's record has no ``init``; each stage after it nests the one it continued)."""
    record, stage = _record(Path(folder)), 1
    while "init" in record:
        record, stage = record["init"], stage + 1
    if stage > len(STAGES):
        raise PriorError(f"{folder} is already the shipped prior's last stage ({stage}); pass an earlier stage to --init")
    return STAGES[stage - 1]


def _load_init(folder: Path, directory: Path, record: dict):
    """The components, tokenizer (copied into ``directory``) and records (its ``record`` and loss
    curves) of a ``train-toy`` folder."""
    import shutil

    from transformers import CLIPTokenizer

    from livesketch.prior.architecture import Components

    if folder.resolve() != directory.resolve():
        shutil.copytree(folder / "tokenizer", directory / "tokenizer", dirs_exist_ok=True)
    parts = Components.from_folder(folder)
    curves = json.loads((folder / "loss.json").read_text(encoding="utf-8"))
    previous = {"record": record, "vae": curves["vae"], "unet": curves["unet"]}
    return parts, CLIPTokenizer.from_pretrained(directory / "tokenizer"), previous


def train_toy(directory: str | Path, config: TrainConfig = TrainConfig(), progress: bool = True) -> Path:
    """Train the toy prior and write it (and its records) into ``directory``; return the folder."""
    from transformers import CLIPTokenizer

    from livesketch.prior.architecture import build_components
    from livesketch.prior.logs import quiet_libraries
    from livesketch.prior.tiny import save_components
    from livesketch.prior.tokenizer import write_tiny_tokenizer
    from livesketch.animator import package_versions

    quiet_libraries()
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    cfg = config
    init_record = _record(Path(cfg.init)) if cfg.init else None  # before the world is drawn: fail fast
    if cfg.anchor_frame not in ANCHOR_FRAMES:
        raise ValueError(f"unknown anchor_frame {cfg.anchor_frame!r}; choose one of {', '.join(ANCHOR_FRAMES)}")
    unknown = set(cfg.motion_weights) - set(MOTIONS)
    if unknown:
        raise ValueError(f"unknown motion {sorted(unknown)[0]!r} in motion_weights; choose from {', '.join(MOTIONS)}")
    times: dict[str, float] = {}
    t0 = time.perf_counter()
    torch.manual_seed(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed + 1)

    clips, labels = render_clips(cfg.clips, cfg.seed, cfg.world, progress=progress)
    times["world_s"] = time.perf_counter() - t0

    if cfg.init:
        parts, tokenizer, previous = _load_init(Path(cfg.init), directory, init_record)
        vae_curve, unet_before = previous["vae"], previous["unet"]
        vae_final = previous["record"]["final_loss"]["vae"]
    else:
        vocab_size = write_tiny_tokenizer(directory / "tokenizer", num_merges=400, corpus=_corpus())
        tokenizer = CLIPTokenizer.from_pretrained(directory / "tokenizer")
        ids = {"vocab_size": vocab_size, "bos_token_id": vocab_size - 2, "eos_token_id": vocab_size - 1, "pad_token_id": vocab_size - 1}
        parts = build_components("toy", text_encoder_overrides=ids)

        t = time.perf_counter()
        vae_losses = train_vae(parts.vae, clips, cfg, gen, progress)
        times["vae_s"] = time.perf_counter() - t
        vae_curve, unet_before = _smooth(vae_losses, 10), []
        vae_final = round(float(np.mean(vae_losses[-20:])), 6)

    t = time.perf_counter()
    mean, std = encode_clips(parts.vae, clips, progress)
    if not cfg.init:  # a continued run keeps its first stage's latent scale
        parts.vae.register_to_config(scaling_factor=float(1.0 / torch.sqrt((mean.pow(2) + std.pow(2)).mean() - mean.mean().pow(2))))
    scaling = float(parts.vae.config.scaling_factor)
    times["encode_s"] = time.perf_counter() - t
    del clips

    unet, text = parts.unet.train(), parts.text_encoder.train()
    params = [*unet.parameters(), *text.parameters()]
    if cfg.text_probe_weight:
        probe = torch.nn.Linear(text.config.hidden_size, len(MOTIONS))
        params += [*probe.parameters()]
    opt = torch.optim.AdamW(params, lr=cfg.lr, weight_decay=cfg.weight_decay)
    alphas = parts.scheduler.alphas_cumprod
    names = list(MOTIONS)
    clip_weights = torch.tensor([float(cfg.motion_weights.get(names[label], 1.0)) for label in labels])
    losses: list[float] = []
    t = time.perf_counter()

    def save(done: int) -> None:
        unet.eval(), text.eval()
        save_components(parts, directory)
        unet.train(), text.train()
        record = {
            "config": asdict(cfg) | ({"init": Path(cfg.init).name} if cfg.init else {}),  # no machine paths
            "steps_done": done,
            "scaling_factor": scaling,
            "vocabulary": MOTIONS,
            "times_s": {k: round(v, 1) for k, v in times.items()} | {"unet_s": round(time.perf_counter() - t, 1), "total_s": round(time.perf_counter() - t0, 1)},
            "parameters": parts.parameter_counts(),
            "versions": package_versions(),
            "final_loss": {"vae": vae_final, "unet": round(float(np.mean(losses[-100:])), 6) if losses else None},
        }
        if cfg.init:
            record["init"] = previous["record"]
        (directory / "training.json").write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
        curves = {"vae": vae_curve, "vae_every": 10, "unet": unet_before + _smooth(losses, 25), "unet_every": 25}
        (directory / "loss.json").write_text(json.dumps(curves) + "\n", encoding="utf-8")
        (directory / "loss.svg").write_text(_loss_svg(curves["unet"] or [1.0], "UNet loss per 25 steps"), encoding="utf-8")
        (directory / "livesketch.json").write_text(json.dumps(RECOMMENDED, indent=1) + "\n", encoding="utf-8")

    with _bar(cfg.steps, "toy unet", progress) as bar:
        for step in range(cfg.steps):
            for g in opt.param_groups:
                g["lr"] = cfg.lr * _lr_factor(step, cfg)
            if cfg.motion_weights:
                idx = torch.multinomial(clip_weights, cfg.batch, replacement=True, generator=gen)
            else:
                idx = torch.randint(0, len(mean), (cfg.batch,), generator=gen)
            z = (mean[idx] + std[idx] * torch.randn(mean[idx].shape, generator=gen)) * scaling
            timesteps = torch.randint(cfg.t_min, len(alphas), (cfg.batch,), generator=gen)
            noise = torch.randn(z.shape, generator=gen)
            start, target = z, noise
            if cfg.anchor_share:
                start, target = _anchor(z, noise, alphas[timesteps], cfg.anchor_share, gen, cfg.anchor_frame)
            noisy = parts.scheduler.add_noise(start, noise, timesteps)
            empty, prompts = [], []
            for i in idx.tolist():  # one draw per clip, then its caption: the stream the shipped weights used
                empty.append(rng.uniform() < cfg.uncond_share)
                prompts.append("" if empty[-1] else caption(names[labels[i]], rng, cfg.world))
            tokens = tokenizer(prompts, padding="max_length", max_length=tokenizer.model_max_length, truncation=True, return_tensors="pt")
            hidden = text(tokens.input_ids)[0]
            pred = unet(noisy, timesteps, encoder_hidden_states=hidden).sample
            weight = (1.0 / alphas[timesteps]).clamp(max=cfg.max_weight)
            loss = (weight * (pred - target).pow(2).mean(dim=(1, 2, 3, 4))).mean()
            if cfg.text_probe_weight:
                target = torch.tensor([-100 if e else int(labels[i]) for e, i in zip(empty, idx.tolist())])
                if (target >= 0).any():
                    loss = loss + cfg.text_probe_weight * torch.nn.functional.cross_entropy(probe(hidden.mean(dim=1)), target, ignore_index=-100)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(params, 1.0)
            opt.step()
            losses.append(float(loss.detach()))
            bar.update(1)
            bar.set_postfix(loss=f"{np.mean(losses[-50:]):.4f}", refresh=False)
            if (step + 1) % cfg.save_every == 0 and step + 1 < cfg.steps:
                save(step + 1)
    times["unet_s"] = time.perf_counter() - t
    save(cfg.steps)
    (directory / "README.md").write_text(
        "# livesketch toy prior\n\nA small TextToVideoSD checkpoint trained by `livesketch prior train-toy` on procedural "
        "line drawings moving in nine ways (see training.json for the settings and times). Vocabulary: "
        + "; ".join(MOTIONS.values()) + ".\n",
        encoding="utf-8",
    )
    return directory
