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
   and where score distillation of a still sketch gets its signal (docs/toy-prior.md). A fresh
   posterior sample z per step, a fresh caption per clip (random subject word, template and the
   clip's motion phrase), and the empty prompt for ``uncond_share`` of the clips so
   classifier-free guidance has its unconditional branch. AdamW with a linear warm-up and a
   cosine decay, gradient norm clipped at 1.

Two additions answer what plain diffusion training lacks for score distillation, which asks for
the motion of a *still* sketch where only the caption can say which way:

* *Anchored clips* (``anchor_share``): a share of the clips is shown as one of their frames held
  still (the noisy input built from that frame repeated, ``anchor_frame``) while the target stays
  the moving clip: the epsilon ``eps + sqrt(ab / (1 - ab)) (still - z)`` whose x0 is the clip
  ``z``. Without them a clip's direction is visible in the noisy clip itself, and the UNet never
  learns to read the caption's direction word.
* *Text probe* (``text_probe_weight``): a training-only linear classifier of the caption's motion
  on the text encoder's output, so the motion words are told apart from the first steps instead
  of sitting at the saddle where neither network gains from separating them.

``init`` continues a trained folder (its VAE kept) on a fresh world with other settings. The
shipped prior is six such stages; their settings are data (``research/toy_stages/stage*.json``,
each with why it was needed, read with :meth:`TrainConfig.from_dict`), and docs/toy-prior.md
gives the commands that reproduce it and the measurements behind each stage.

The folder gets the TextToVideoSDPipeline layout (``load_prior`` reads it like ModelScope), the
recommended animation settings (``livesketch.json``), ``training.json`` (settings, stage times,
parameter counts, versions) and the loss curve (``loss.json`` and ``loss.svg``). The checkpoint is
also written every ``save_every`` steps, so a long run can be used while it trains.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import numpy as np
import torch

from livesketch.errors import PriorError
from livesketch.prior.toy.world import MOTIONS, SUBJECTS, TEMPLATES, WorldConfig, caption, render_clips

#: the settings ``animate`` uses with this prior (written to ``livesketch.json`` next to the weights,
#: where every entry point reads them): 8 frames at its 64 px render size, the paper's guidance,
#: timesteps within the trained range (high noise, where the text matters), the global rate raised
#: for a 100-step run (to 5e-3: at 1e-2 translations went twice as far as the world's), the
#: translation weight at 2.25 px per unit, a global path that can only move,
#: turn and scale (no shear, one scale for x and y: the world's motions are rigid, and the full
#: affine let the score squash or slant the drawing in every frame), and the clip anchored at its
#: mean pose (its anchored clips hold a middle frame, so the drawing it was taught sits in the
#: middle of the motion). The measurements behind each value are in docs/toy-prior.md.
RECOMMENDED = {
    "animate": {
        "steps": 100,
        "frames": 8,
        "size": 64,
        "guidance_local": 30.0,
        "guidance_global": 40.0,
        "lr_local": 2e-3,
        "lr_global": 5e-3,
        "translation": 2.25,
        "scale": 0.02,
        "shear": 0.0,
        "uniform_scale": True,
        "anchor": "mean",
    },
    "sds": {"t_min": 400, "t_max": 950},
}


#: the frame an anchored clip holds (``TrainConfig.anchor_frame``)
ANCHOR_FRAMES = ("random", "middle")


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
            separating them while the UNet ignores them. The probe separates the motion words
            from the start. 0 turns it off.
        anchor_share: share of clips whose noisy input is built from one of their frames held still
            (a random frame, repeated) while the target stays the moving clip: the model is asked
            for the motion of a still drawing, the question score distillation asks of a still
            sketch (module docstring, "Anchored clips"). 0 turns it off.
        anchor_frame: the frame an anchored clip holds (``ANCHOR_FRAMES``): ``random``, or
            ``middle``, the motion through the drawing (matches the field's ``anchor="mean"``,
            whose mean pose is the middle of a steady motion). A random frame leaves the model to
            guess where in the motion the drawing sits, which for a turn blurs the target over
            the whole range.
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

    @classmethod
    def from_dict(cls, settings: dict) -> TrainConfig:
        """The config a JSON object of these fields describes (``world`` as a dict of WorldConfig's)."""
        return config_from_dict(cls, settings, "training")


def config_from_dict(cls, settings: dict, kind: str):
    """The ``cls`` (a training config dataclass with a ``world`` field) a JSON object of its fields
    describes; ``world`` as a dict of WorldConfig's fields, those it leaves out as in ``cls``'s
    default world. An unknown field is a PriorError naming ``kind`` (``training``, ``Wan training``)
    and the class."""
    unknown = set(settings) - {f.name for f in fields(cls)}
    if unknown:
        raise PriorError(f"unknown {kind} setting {sorted(unknown)[0]!r}; use the fields of {cls.__name__}")
    settings = dict(settings)
    if isinstance(settings.get("world"), dict):
        world = settings["world"]
        bad = set(world) - {f.name for f in fields(WorldConfig)}
        if bad:
            raise PriorError(f"unknown world setting {sorted(bad)[0]!r}; use the fields of WorldConfig")
        changes = {k: tuple(v) if isinstance(v, list) else v for k, v in world.items()}
        settings["world"] = replace(cls().world, **changes)
    return cls(**settings)


def _bar(total: int, desc: str, progress: bool):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="step", disable=not progress, dynamic_ncols=True)


def _corpus(motions: tuple[str, ...]) -> list[str]:
    """The words the tokenizer of a first stage learns its merges from: the phrases of the world's
    ``motions``, the templates and the subjects."""
    words = (
        " ".join([MOTIONS[m] for m in motions] + list(TEMPLATES))
        .replace("{subject}", "")
        .replace("{phrase}", "")
        .replace(".", "")
    )
    return words.split() * 20 + list(SUBJECTS)


def _ink_weighted_loss(recon: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    ink = (1.0 - target) / 2.0  # target in [-1, 1]: white 0, black 1
    return ((recon - target).pow(2) * (1.0 + 10.0 * ink.mean(dim=1, keepdim=True))).mean()


def fit_autoencoder(
    vae,
    samples: torch.Tensor,
    to_input: Callable[[torch.Tensor], torch.Tensor],
    cfg,
    gen: torch.Generator,
    desc: str,
    progress: bool,
) -> list[float]:
    """Fit ``vae`` to batches of ``cfg.vae_batch`` uint8 ``samples`` (made its input by ``to_input``):
    the ink-weighted error plus ``cfg.kl_weight`` times the KL term, AdamW at ``cfg.vae_lr`` with a
    cosine decay over ``cfg.vae_steps`` steps; returns the loss per step."""
    opt = torch.optim.AdamW(vae.parameters(), lr=cfg.vae_lr, weight_decay=0.0)
    vae.train()
    losses = []
    with _bar(cfg.vae_steps, desc, progress) as bar:
        for step in range(cfg.vae_steps):
            for g in opt.param_groups:
                g["lr"] = cfg.vae_lr * 0.5 * (1 + math.cos(math.pi * step / cfg.vae_steps))
            x = to_input(samples[torch.randint(0, len(samples), (cfg.vae_batch,), generator=gen)])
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
def posterior_moments(
    vae, samples: torch.Tensor, to_input: Callable[[torch.Tensor], torch.Tensor], chunk: int, desc: str, progress: bool
) -> tuple[torch.Tensor, torch.Tensor]:
    """The posterior mean and std of every one of ``samples``, encoded ``chunk`` at a time."""
    vae.eval()
    means, stds = [], []
    with _bar(math.ceil(len(samples) / chunk), desc, progress) as bar:
        for part in samples.split(chunk):
            posterior = vae.encode(to_input(part)).latent_dist
            means.append(posterior.mean)
            stds.append(posterior.std)
            bar.update(1)
    return torch.cat(means), torch.cat(stds)


def _image(frames: torch.Tensor) -> torch.Tensor:
    """uint8 frames -> float in [-1, 1], the autoencoder's input."""
    return frames.float() / 127.5 - 1.0


def train_vae(vae, clips: torch.Tensor, cfg: TrainConfig, gen: torch.Generator, progress: bool) -> list[float]:
    """Stage 2: fit the autoencoder to frames drawn from ``clips``; returns the loss per step."""
    return fit_autoencoder(vae, clips.flatten(0, 1), _image, cfg, gen, "toy vae", progress)


def encode_clips(vae, clips: torch.Tensor, progress: bool, chunk: int = 256) -> tuple[torch.Tensor, torch.Tensor]:
    """Stage 3: posterior mean and std (N, C, F, h, w) of every clip, unscaled."""
    n, f = clips.shape[:2]

    def shape(x: torch.Tensor) -> torch.Tensor:
        return x.reshape(n, f, *x.shape[1:]).permute(0, 2, 1, 3, 4).contiguous()

    mean, std = posterior_moments(vae, clips.flatten(0, 1), _image, chunk, "toy latents", progress)
    return shape(mean), shape(std)


def _anchor(
    z: torch.Tensor,
    noise: torch.Tensor,
    alpha_bar: torch.Tensor,
    share: float,
    gen: torch.Generator,
    held: str = "random",
):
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


def _random_streams(seed: int) -> tuple[torch.Generator, np.random.Generator]:
    """A run's random streams from its seed: torch's global seed (the initial weights), the torch
    generator of every draw of training, and the numpy generator of the captions (``seed + 1``)."""
    torch.manual_seed(seed)
    return torch.Generator().manual_seed(seed), np.random.default_rng(seed + 1)


def _lr_factor(step: int, cfg) -> float:
    """The rate's factor at ``step``: a linear warm-up over ``cfg.warmup`` steps, then a cosine
    decay to 0.1 at ``cfg.steps``."""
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
        f'<rect width="{w}" height="{h}" fill="white"/>'
        f'<text x="{pad}" y="18">{title} (log10 from {lo:.2f} to {hi:.2f})</text>'
        f'<polyline points="{pts}" fill="none" stroke="black" stroke-width="1"/></svg>\n'
    )


def descend(opt, loss: torch.Tensor, params: list, lr: float, losses: list[float], bar) -> None:
    """One AdamW step at rate ``lr`` on ``loss`` with the gradient norm clipped at 1; the loss joins
    ``losses`` and the bar shows the mean of the last 50."""
    for g in opt.param_groups:
        g["lr"] = lr
    opt.zero_grad(set_to_none=True)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(params, 1.0)
    opt.step()
    losses.append(float(loss.detach()))
    bar.update(1)
    bar.set_postfix(loss=f"{np.mean(losses[-50:]):.4f}", refresh=False)


def write_records(directory: Path, record: dict, curves: dict, curve: str, title: str, recommended: dict) -> None:
    """A trained folder's records: ``training.json`` (``record``), ``loss.json`` (``curves``),
    ``loss.svg`` (``curves[curve]`` under ``title``) and ``livesketch.json`` (``recommended``)."""
    (directory / "training.json").write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    (directory / "loss.json").write_text(json.dumps(curves) + "\n", encoding="utf-8")
    (directory / "loss.svg").write_text(_loss_svg(curves[curve] or [1.0], title), encoding="utf-8")
    (directory / "livesketch.json").write_text(json.dumps(recommended, indent=1) + "\n", encoding="utf-8")


def _smooth(values: list[float], every: int) -> list[float]:
    return [round(float(np.mean(values[i : i + every])), 6) for i in range(0, len(values), every)]


def _record(folder: Path) -> dict:
    """The ``training.json`` of a folder written by ``train-toy``."""
    path = Path(folder) / "training.json"
    if not path.is_file():
        raise PriorError(
            f"{folder} is not a folder written by `livesketch prior train-toy` (no training.json); pass one to --init"
        )
    return json.loads(path.read_text(encoding="utf-8"))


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

    from livesketch.optim.provenance import package_versions
    from livesketch.prior.architecture import build_components
    from livesketch.prior.diffusers_prior import prompt_embeddings
    from livesketch.prior.logs import quiet_libraries
    from livesketch.prior.tiny import save_components
    from livesketch.prior.tokenizer import write_tiny_tokenizer

    quiet_libraries()
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    cfg = config
    init_record = _record(Path(cfg.init)) if cfg.init else None  # before the world is drawn: fail fast
    if cfg.anchor_frame not in ANCHOR_FRAMES:
        raise ValueError(f"unknown anchor_frame {cfg.anchor_frame!r}; choose one of {', '.join(ANCHOR_FRAMES)}")
    names = list(cfg.world.motions)
    unknown = set(cfg.motion_weights) - set(names)
    if unknown:
        raise ValueError(f"unknown motion {sorted(unknown)[0]!r} in motion_weights; choose from {', '.join(names)}")
    times: dict[str, float] = {}
    t0 = time.perf_counter()
    gen, rng = _random_streams(cfg.seed)

    clips, labels = render_clips(cfg.clips, cfg.seed, cfg.world, progress=progress)
    times["world_s"] = time.perf_counter() - t0

    if cfg.init:
        parts, tokenizer, previous = _load_init(Path(cfg.init), directory, init_record)
        vae_curve, unet_before = previous["vae"], previous["unet"]
        vae_final = previous["record"]["final_loss"]["vae"]
    else:
        vocab_size = write_tiny_tokenizer(directory / "tokenizer", num_merges=400, corpus=_corpus(cfg.world.motions))
        tokenizer = CLIPTokenizer.from_pretrained(directory / "tokenizer")
        ids = {
            "vocab_size": vocab_size,
            "bos_token_id": vocab_size - 2,
            "eos_token_id": vocab_size - 1,
            "pad_token_id": vocab_size - 1,
        }
        parts = build_components("toy", text_encoder_overrides=ids)

        t = time.perf_counter()
        vae_losses = train_vae(parts.vae, clips, cfg, gen, progress)
        times["vae_s"] = time.perf_counter() - t
        vae_curve, unet_before = _smooth(vae_losses, 10), []
        vae_final = round(float(np.mean(vae_losses[-20:])), 6)

    t = time.perf_counter()
    mean, std = encode_clips(parts.vae, clips, progress)
    if not cfg.init:  # a continued run keeps its first stage's latent scale
        parts.vae.register_to_config(
            scaling_factor=float(1.0 / torch.sqrt((mean.pow(2) + std.pow(2)).mean() - mean.mean().pow(2)))
        )
    scaling = float(parts.vae.config.scaling_factor)
    times["encode_s"] = time.perf_counter() - t
    del clips

    unet, text = parts.unet.train(), parts.text_encoder.train()
    params = [*unet.parameters(), *text.parameters()]
    if cfg.text_probe_weight:
        probe = torch.nn.Linear(text.config.hidden_size, len(names))
        params += [*probe.parameters()]
    opt = torch.optim.AdamW(params, lr=cfg.lr, weight_decay=cfg.weight_decay)
    alphas = parts.scheduler.alphas_cumprod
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
            "vocabulary": {m: MOTIONS[m] for m in names},
            "times_s": {k: round(v, 1) for k, v in times.items()}
            | {"unet_s": round(time.perf_counter() - t, 1), "total_s": round(time.perf_counter() - t0, 1)},
            "parameters": parts.parameter_counts(),
            "versions": package_versions(),
            "final_loss": {"vae": vae_final, "unet": round(float(np.mean(losses[-100:])), 6) if losses else None},
        }
        if cfg.init:
            record["init"] = previous["record"]
        curves = {"vae": vae_curve, "vae_every": 10, "unet": unet_before + _smooth(losses, 25), "unet_every": 25}
        write_records(directory, record, curves, "unet", "UNet loss per 25 steps", RECOMMENDED)

    with _bar(cfg.steps, "toy unet", progress) as bar:
        for step in range(cfg.steps):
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
            hidden = prompt_embeddings(tokenizer, text, prompts, torch.device("cpu"))
            pred = unet(noisy, timesteps, encoder_hidden_states=hidden).sample
            weight = (1.0 / alphas[timesteps]).clamp(max=cfg.max_weight)
            loss = (weight * (pred - target).pow(2).mean(dim=(1, 2, 3, 4))).mean()
            if cfg.text_probe_weight:
                target = torch.tensor([-100 if e else int(labels[i]) for e, i in zip(empty, idx.tolist())])
                if (target >= 0).any():
                    loss = loss + cfg.text_probe_weight * torch.nn.functional.cross_entropy(
                        probe(hidden.mean(dim=1)), target, ignore_index=-100
                    )
            descend(opt, loss, params, cfg.lr * _lr_factor(step, cfg), losses, bar)
            if (step + 1) % cfg.save_every == 0 and step + 1 < cfg.steps:
                save(step + 1)
    times["unet_s"] = time.perf_counter() - t
    save(cfg.steps)
    (directory / "README.md").write_text(
        "# livesketch toy prior\n\n"
        "A small TextToVideoSD checkpoint trained by `livesketch prior train-toy` on procedural "
        f"line drawings moving in {len(names)} ways (see training.json for the settings and times). Vocabulary: "
        + "; ".join(MOTIONS[m] for m in names)
        + ".\n",
        encoding="utf-8",
    )
    return directory
