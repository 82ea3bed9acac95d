"""Train a toy prior in Wan's own classes: ``livesketch prior train-toy DIR --family wan``.

The same procedural world as the toy prior (``world.py``), the same four seeded stages as its
trainer (``train.py``), in the WanPipeline format, so ``load_prior`` reads the result by the code
path of the hub model (``configs/toy-wan``: WanTransformer3DModel, AutoencoderKLWan,
UMT5EncoderModel behind a T5 tokenizer learnt from the world's words, the flow-prediction
scheduler):

1. *World*: ``clips`` clips of ``world.frames`` frames (default 9: 4k + 1, what the causal VAE
   encodes without padding) at ``world.resolution`` px (default 64: eight latent pixels a side
   after the VAE's 8x).
2. *VAE*: the causal AutoencoderKLWan on whole clips, ``vae_steps`` steps of the toy trainer's
   ink-weighted reconstruction error plus a tiny KL term. Then its ``latents_mean`` and
   ``latents_std`` are set per channel from the posterior over the data (mean, and the standard
   deviation of mean + noise), the statistics Wan's own VAE ships, so the normalised latents
   (``wan_latents.normalise``, as inference computes them) are zero-mean and of unit variance.
3. *Latents*: every clip's posterior mean and std, once.
4. *Transformer + text encoder*: trained jointly from scratch for ``steps`` steps on the flow
   objective ``|| (e - z) - v(z_s, 1000 s, text(c)) ||^2``, z_s = (1 - s) z + s e, with the very
   functions flow SDS uses (``flow_sds.noisy_latents``, ``model_timestep``, ``velocity_target``),
   s = shift(u) for u ~ U[0, 1) and the flow shift ``shift`` (the recommended SDS's), a fresh
   posterior sample z per step, a fresh caption per clip and the empty prompt for
   ``uncond_share`` of them (classifier-free guidance's unconditional branch); prompts are
   embedded as ``WanPrior`` embeds them (512 masked tokens). AdamW, linear warm-up then cosine
   decay, gradient norm clipped at 1.

The folder gets the Wan layout, ``livesketch.json`` (``RECOMMENDED``: the toy prior's animation
settings at this world's frames and size, flow SDS at the family's defaults; a starting point,
not yet measured on this prior), ``training.json`` and the loss curves. The toy prior's research
additions (anchored clips, the text probe, stages continued with ``--init``) are not carried over.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from livesketch.errors import PriorError
from livesketch.prior.toy.train import RECOMMENDED as TOY_RECOMMENDED
from livesketch.prior.toy.train import (
    _bar,
    _corpus,
    _lr_factor,
    _random_streams,
    _smooth,
    config_from_dict,
    descend,
    fit_autoencoder,
    posterior_moments,
    write_records,
)
from livesketch.prior.toy.world import MOTIONS, WorldConfig, caption, render_clips

#: what ``animate`` uses with a Wan toy prior (its ``livesketch.json``): the toy prior's settings
#: at this world's 9 frames, flow SDS at the family's defaults, scored at the world's resolution
RECOMMENDED = {
    "animate": {"recipe": "paper"} | TOY_RECOMMENDED["animate"] | {"frames": 9},
    "sds": {"s_min": 0.02, "s_max": 0.98, "shift": 3.0, "weighting": "1-alpha_bar"},
    "prior": {"resolution": [64, 64]},
}


@dataclass
class WanTrainConfig:
    """Everything that determines a Wan toy prior (the fields mean what TrainConfig's do).

    Attributes:
        steps: transformer + text-encoder optimisation steps.
        seed: seeds the world, the initial weights and every random draw of training.
        clips: procedural clips rendered for training.
        batch: clips per transformer step.
        lr, warmup, weight_decay: AdamW's peak rate, its linear warm-up steps, its decay.
        vae_steps, vae_batch, vae_lr, kl_weight: the autoencoder stage (clips per step).
        uncond_share: share of captions replaced by the empty prompt.
        shift: the flow shift of the training levels, s = shift u / (1 + (shift - 1) u).
        save_every: write the checkpoint every this many transformer steps (and at the end).
        world: the procedural world (9 frames at 64 px unless told).
    """

    steps: int = 3000
    seed: int = 0
    clips: int = 6000
    batch: int = 8
    lr: float = 2e-3
    warmup: int = 200
    weight_decay: float = 0.01
    vae_steps: int = 300
    vae_batch: int = 8
    vae_lr: float = 2e-3
    kl_weight: float = 1e-6
    uncond_share: float = 0.15
    shift: float = 3.0
    save_every: int = 500
    world: WorldConfig = field(default_factory=lambda: WorldConfig(frames=9, resolution=64))

    @classmethod
    def from_dict(cls, settings: dict) -> WanTrainConfig:
        """The config a JSON object of these fields describes (``world`` as a dict of WorldConfig's,
        over the 9 frames at 64 px)."""
        return config_from_dict(cls, settings, "Wan training")


def _video(clips: torch.Tensor) -> torch.Tensor:
    """uint8 (N, F, 3, H, W) -> (N, 3, F, H, W) in [-1, 1], the layout the causal VAE takes."""
    return (clips.float() / 127.5 - 1.0).permute(0, 2, 1, 3, 4)


def train_vae(vae, clips: torch.Tensor, cfg: WanTrainConfig, gen: torch.Generator, progress: bool) -> list[float]:
    """Stage 2: fit the causal autoencoder to whole clips; returns the loss per step."""
    return fit_autoencoder(vae, clips, _video, cfg, gen, "toy-wan vae", progress)


def encode_clips(vae, clips: torch.Tensor, progress: bool, chunk: int = 32) -> tuple[torch.Tensor, torch.Tensor]:
    """Stage 3: posterior mean and std (N, C, T, h, w) of every clip, not normalised."""
    return posterior_moments(vae, clips, _video, chunk, "toy-wan latents", progress)


def latent_statistics(mean: torch.Tensor, std: torch.Tensor) -> tuple[list[float], list[float]]:
    """Per channel: the mean of the posterior means, and the standard deviation of a posterior
    sample (E[mean^2 + std^2] - E[mean]^2) over the data."""
    dims = (0, 2, 3, 4)
    centre = mean.mean(dim=dims)
    spread = ((mean.pow(2) + std.pow(2)).mean(dim=dims) - centre.pow(2)).clamp_min(1e-12).sqrt()
    return [round(float(v), 6) for v in centre], [round(float(v), 6) for v in spread]


def train_toy_wan(directory: str | Path, config: WanTrainConfig = WanTrainConfig(), progress: bool = True) -> Path:
    """Train the Wan toy prior and write it (and its records) into ``directory``; return the folder."""
    from transformers import AutoTokenizer

    from livesketch.optim.provenance import package_versions
    from livesketch.prior.architecture import build_component
    from livesketch.prior.flow_sds import model_timestep, noisy_latents, shift_sigma, velocity_target
    from livesketch.prior.logs import quiet_libraries
    from livesketch.prior.t5_tokenizer import write_tiny_t5_tokenizer
    from livesketch.prior.tiny import save_wan_components
    from livesketch.prior.wan_latents import causal_frame_count, normalise
    from livesketch.prior.wan_prior import TEXT_TOKENS, prompt_embeddings

    quiet_libraries()
    cfg = config
    if causal_frame_count(cfg.world.frames) != cfg.world.frames:
        raise PriorError(f"a Wan toy world needs 4k + 1 frames per clip (9, 13, 17), not {cfg.world.frames}")
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    names = list(cfg.world.motions)
    times: dict[str, float] = {}
    t0 = time.perf_counter()
    gen, rng = _random_streams(cfg.seed)

    clips, labels = render_clips(cfg.clips, cfg.seed, cfg.world, progress=progress)
    times["world_s"] = time.perf_counter() - t0

    vocab_size = write_tiny_t5_tokenizer(directory / "tokenizer", corpus=_corpus(cfg.world.motions))
    tokenizer = AutoTokenizer.from_pretrained(directory / "tokenizer")
    parts = {
        name: build_component("toy-wan", name, overrides={"vocab_size": vocab_size} if name == "text_encoder" else None)
        for name in ("transformer", "vae", "text_encoder", "scheduler")
    }
    t = time.perf_counter()
    vae_losses = train_vae(parts["vae"], clips, cfg, gen, progress)
    times["vae_s"] = time.perf_counter() - t

    t = time.perf_counter()
    mean, std = encode_clips(parts["vae"], clips, progress)
    latents_mean, latents_std = latent_statistics(mean, std)
    parts["vae"].register_to_config(latents_mean=latents_mean, latents_std=latents_std)
    times["encode_s"] = time.perf_counter() - t
    del clips

    transformer, text = parts["transformer"].train(), parts["text_encoder"].train()
    params = [*transformer.parameters(), *text.parameters()]
    opt = torch.optim.AdamW(params, lr=cfg.lr, weight_decay=cfg.weight_decay)
    losses: list[float] = []
    t = time.perf_counter()

    def save(done: int) -> None:
        transformer.eval(), text.eval()
        save_wan_components(parts, directory)
        transformer.train(), text.train()
        counts = {k: sum(p.numel() for p in parts[k].parameters()) for k in ("transformer", "vae", "text_encoder")}
        record = {
            "config": asdict(cfg),
            "family": "wan",
            "steps_done": done,
            "latents_mean": latents_mean,
            "latents_std": latents_std,
            "vocabulary": {m: MOTIONS[m] for m in names},
            "times_s": {k: round(v, 1) for k, v in times.items()}
            | {"transformer_s": round(time.perf_counter() - t, 1), "total_s": round(time.perf_counter() - t0, 1)},
            "parameters": counts,
            "versions": package_versions(),
            "final_loss": {
                "vae": round(float(np.mean(vae_losses[-20:])), 6),
                "transformer": round(float(np.mean(losses[-100:])), 6) if losses else None,
            },
        }
        curves = {"vae": _smooth(vae_losses, 10), "vae_every": 10, "transformer": _smooth(losses, 25)}
        curves["transformer_every"] = 25
        write_records(directory, record, curves, "transformer", "transformer loss per 25 steps", RECOMMENDED)

    with _bar(cfg.steps, "toy-wan transformer", progress) as bar:
        for step in range(cfg.steps):
            idx = torch.randint(0, len(mean), (cfg.batch,), generator=gen)
            z = normalise(mean[idx] + std[idx] * torch.randn(mean[idx].shape, generator=gen), parts["vae"])
            sigma = shift_sigma(torch.rand((cfg.batch,), generator=gen), cfg.shift)
            noise = torch.randn(z.shape, generator=gen)
            prompts = [
                "" if rng.uniform() < cfg.uncond_share else caption(names[labels[i]], rng, cfg.world)
                for i in idx.tolist()
            ]
            hidden = prompt_embeddings(tokenizer, text, prompts, TEXT_TOKENS, torch.device("cpu"))
            pred = transformer(
                noisy_latents(z, noise, sigma), model_timestep(sigma), encoder_hidden_states=hidden
            ).sample
            loss = (pred - velocity_target(z, noise)).pow(2).mean()
            descend(opt, loss, params, cfg.lr * _lr_factor(step, cfg), losses, bar)
            if (step + 1) % cfg.save_every == 0 and step + 1 < cfg.steps:
                save(step + 1)
    times["transformer_s"] = time.perf_counter() - t
    save(cfg.steps)
    (directory / "README.md").write_text(
        "# livesketch toy prior in Wan's classes\n\n"
        "A small WanPipeline checkpoint trained by `livesketch prior train-toy --family wan` on procedural "
        f"line drawings moving in {len(names)} ways, with the flow-matching objective (see training.json). "
        "Vocabulary: " + "; ".join(MOTIONS[m] for m in names) + ".\n",
        encoding="utf-8",
    )
    return directory
