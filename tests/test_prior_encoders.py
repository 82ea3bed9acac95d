"""The tiny encoder (TAESD), encoder checkpointing on demand, and the real-weights loading fixes."""

from __future__ import annotations

import shutil

import pytest
import torch
from diffusers import AutoencoderTiny
from safetensors.torch import load_file, save_file

from livesketch.errors import AnimationError, PriorError
from livesketch.optim.config import RunSettings
from livesketch.prior import load_prior, make_tiny
from livesketch.prior.architecture import build_component
from livesketch.prior.base import PromptEmbedding
from livesketch.prior.checkpoint import resolve_checkpoint
from livesketch.prior.latents import encode_latents
from livesketch.prior.memory import saved_bytes_per_frame, should_checkpoint


@pytest.fixture(scope="module")
def tiny_dir(tmp_path_factory):
    return make_tiny(tmp_path_factory.mktemp("tiny") / "ckpt")


@pytest.fixture(scope="module")
def taesd_dir(tmp_path_factory):
    """A tiny random AutoencoderTiny in diffusers format (what madebyollin/taesd is, at full size)."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        model = build_component("tiny", "tiny_encoder")
    folder = tmp_path_factory.mktemp("taesd") / "taesd"
    model.save_pretrained(folder)
    return folder


def _embedding(prior) -> PromptEmbedding:
    dim = prior.unet.config.cross_attention_dim
    return PromptEmbedding(cond=torch.ones(1, 77, dim), uncond=torch.zeros(1, 77, dim))


def test_taesd_encoder_scores_in_the_unscaled_latent_space(tiny_dir, taesd_dir):
    prior = load_prior(tiny_dir, device="cpu", num_frames=2, encoder=str(taesd_dir))
    assert isinstance(prior.vae, AutoencoderTiny) and prior.vae.config.scaling_factor == 1.0
    images = torch.rand(2, 3, 64, 64) * 2 - 1
    latents = encode_latents(prior.vae, images, chunk_size=1)
    # TAESD's output is already the SD VAE latent times 0.18215: nothing more is multiplied, no noise
    assert torch.allclose(latents, prior.vae.encode(images).latents, atol=1e-6)
    assert latents.shape == (2, 4, 8, 8)
    assert torch.allclose(latents, encode_latents(prior.vae, images, chunk_size=2), atol=1e-6)  # deterministic
    frames = torch.rand(2, 3, 64, 64, requires_grad=True)
    prior.sds_loss(frames, _embedding(prior), 30.0, torch.Generator().manual_seed(0)).backward()
    assert frames.grad is not None and torch.isfinite(frames.grad).all() and frames.grad.abs().sum() > 0


def test_the_vae_is_scaled_by_its_factor_and_loses_its_decoder(tiny_dir):
    prior = load_prior(tiny_dir, device="cpu", num_frames=2)
    assert prior.vae.decoder is None  # SDS never decodes
    images = torch.rand(2, 3, 64, 64) * 2 - 1
    posterior = prior.vae.encode(images).latent_dist
    eps = torch.randn(posterior.mean.shape, generator=torch.Generator().manual_seed(3))
    latents = encode_latents(prior.vae, images, generator=torch.Generator().manual_seed(3))
    # a posterior sample (the paper's), times the SD VAE's 0.18215
    assert torch.allclose(latents, (posterior.mean + posterior.std * eps) * 0.18215, atol=1e-6)


def test_missing_tiny_encoder_is_a_one_line_prior_error(tiny_dir, tmp_path):
    with pytest.raises(PriorError, match="does not exist") as info:
        load_prior(tiny_dir, device="cpu", encoder=str(tmp_path / "nowhere" / "x"))
    assert "\n" not in str(info.value)


def test_checkpointing_policy_and_measured_activation_size():
    vae = build_component("modelscope", "vae", device="meta")
    per_frame = saved_bytes_per_frame(vae, (256, 256), torch.float16)
    assert 0.3e9 < per_frame < 0.5e9  # ~0.41 GB per 256 px frame in fp16
    assert should_checkpoint("auto", 24 * per_frame, free=16 * 10**9)  # a 16 GB card must checkpoint
    assert not should_checkpoint("auto", 24 * per_frame, free=76 * 10**9)  # an H100 need not
    assert should_checkpoint("on", 0, 10**12) and not should_checkpoint("off", 10**12, 0)
    with pytest.raises(ValueError):
        should_checkpoint("sometimes", 0, 0)


def test_checkpointing_on_and_off_give_the_same_gradient(tiny_dir):
    grads = []
    for policy in ("on", "off"):
        prior = load_prior(tiny_dir, device="cpu", num_frames=2, checkpointing=policy)
        assert prior.checkpointed is (policy == "on")
        frames = torch.rand(2, 3, 64, 64, generator=torch.Generator().manual_seed(1)).requires_grad_(True)
        prior.sds_loss(frames, _embedding(prior), 30.0, torch.Generator().manual_seed(0)).backward()
        grads.append(frames.grad)
    assert torch.allclose(grads[0], grads[1], atol=1e-5, rtol=1e-4)


def test_missing_weights_are_a_one_line_prior_error(tiny_dir, tmp_path):
    broken = tmp_path / "broken"
    shutil.copytree(tiny_dir, broken)
    path = broken / "unet" / "diffusion_pytorch_model.safetensors"
    state = load_file(path)
    del state[sorted(state)[0]]
    save_file(state, path)
    with pytest.raises(PriorError, match="lack 1 tensors") as info:
        load_prior(broken, device="cpu")
    assert "\n" not in str(info.value) and "meta" not in str(info.value)


def test_a_bin_only_checkpoint_loads_without_error_lines(tiny_dir, tmp_path, capfd):
    old = tmp_path / "old"
    shutil.copytree(tiny_dir, old)
    for sub, name in (
        ("unet", "diffusion_pytorch_model"),
        ("vae", "diffusion_pytorch_model"),
        ("text_encoder", "model"),
    ):
        path = old / sub / f"{name}.safetensors"
        torch.save(load_file(path), old / sub / ("pytorch_model.bin" if sub == "text_encoder" else f"{name}.bin"))
        path.unlink()
    capfd.readouterr()
    prior = load_prior(old, device="cpu", num_frames=2)
    prior.encode_prompt("a cat")
    captured = capfd.readouterr()
    assert "rror" not in captured.err + captured.out


def test_the_cache_under_the_old_model_id_serves_the_new_default(tiny_dir, tmp_path, monkeypatch):
    from huggingface_hub import constants

    from livesketch.prior.checkpoint import DEFAULT_PRIOR

    assert DEFAULT_PRIOR == "ali-vilab/text-to-video-ms-1.7b"
    repo = tmp_path / "hub" / "models--damo-vilab--text-to-video-ms-1.7b"
    shutil.copytree(tiny_dir, repo / "snapshots" / "abc123")
    (repo / "refs").mkdir()
    (repo / "refs" / "main").write_text("abc123")
    monkeypatch.setattr(constants, "HF_HUB_CACHE", str(tmp_path / "hub"))
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    found = resolve_checkpoint(DEFAULT_PRIOR, prefer_fp16=False)
    assert found.name == DEFAULT_PRIOR and found.folder == repo / "snapshots" / "abc123"


def test_cuda_n_devices_are_accepted_by_the_run_settings():
    if torch.cuda.is_available():
        RunSettings(device="cuda:0").validate()
    else:
        with pytest.raises(AnimationError, match="CUDA was requested"):
            RunSettings(device="cuda:1").validate()
    with pytest.raises(AnimationError, match="unknown device|not supported"):
        RunSettings(device="tpu").validate()
