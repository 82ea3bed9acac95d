"""``livesketch prior train-toy DIR --family wan``: a smoke run (a few clips, two steps of each
stage) writes a WanPipeline folder that the same loader reads as the hub model's, with per-channel
latent statistics measured on its data."""

from __future__ import annotations

import json

import pytest
import torch

from livesketch.cli import main
from livesketch.errors import PriorError
from livesketch.prior import WanPrior, load_prior
from livesketch.prior.toy.train_wan import WanTrainConfig, latent_statistics, train_toy_wan


def test_a_two_step_wan_toy_prior_trains_and_loads(tmp_path, one_torch_thread):
    folder = tmp_path / "toy-wan"
    settings = tmp_path / "settings.json"
    config = {"clips": 4, "batch": 2, "vae_steps": 2, "vae_batch": 2, "save_every": 100, "warmup": 1}
    settings.write_text(json.dumps(config))
    assert main(["prior", "train-toy", str(folder), "--family", "wan", "--steps", "2", "--config", str(settings)]) == 0
    record = json.loads((folder / "training.json").read_text())
    assert record["steps_done"] == 2 and record["family"] == "wan" and record["config"]["world"]["frames"] == 9
    assert len(json.loads((folder / "loss.json").read_text())["transformer"]) == 1  # two steps, one 25-step mean
    vae = json.loads((folder / "vae" / "config.json").read_text())
    assert vae["latents_mean"] == record["latents_mean"] and len(vae["latents_std"]) == vae["z_dim"]
    assert vae["latents_std"] != [1.0] * vae["z_dim"]  # measured on the clips, not the config's identity
    prior = load_prior(folder, device="cpu", num_frames=9)
    assert isinstance(prior, WanPrior) and prior.resolution == (64, 64)
    assert sum(p.stat().st_size for p in folder.rglob("*") if p.is_file()) < 20e6
    frames = torch.rand((9, 3, 64, 64), generator=torch.Generator().manual_seed(0), requires_grad=True)
    prior.sds_loss(frames, prior.encode_prompt("A cat moving to the right."), 30.0).backward()
    assert torch.isfinite(frames.grad).all()


def test_wan_toy_settings_are_checked():
    with pytest.raises(PriorError, match="4k \\+ 1 frames"):
        train_toy_wan("/nonexistent/never-written", WanTrainConfig.from_dict({"world": {"frames": 8}}), progress=False)
    with pytest.raises(PriorError, match="unknown Wan training setting 'anchor_share'"):
        WanTrainConfig.from_dict({"anchor_share": 0.5})
    assert main(["prior", "train-toy", "/nonexistent/x", "--family", "wan", "--init", "/nonexistent/y"]) == 2


def test_latent_statistics_are_those_of_a_posterior_sample():
    gen = torch.Generator().manual_seed(0)
    mean = torch.randn((200, 2, 3, 4, 4), generator=gen) * torch.tensor([2.0, 0.5]).view(1, 2, 1, 1, 1)
    mean = mean + torch.tensor([1.0, -3.0]).view(1, 2, 1, 1, 1)
    std = torch.full_like(mean, 1.5)
    centre, spread = latent_statistics(mean, std)
    assert centre == pytest.approx([1.0, -3.0], abs=0.1)
    assert spread == pytest.approx([(4 + 2.25) ** 0.5, (0.25 + 2.25) ** 0.5], rel=0.05)
