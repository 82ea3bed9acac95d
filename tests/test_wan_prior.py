"""The Wan family on tiny random checkpoints in WanPipeline's format: recognised by the loader,
refused when its scheduler is not flow matching, frames padded to 4k + 1, latents normalised and
prompts embedded exactly as diffusers' Wan pipelines do, the text encoder released after use."""

from __future__ import annotations

import gc
import json
import shutil
import weakref

import pytest
import torch

from livesketch.errors import PriorError
from livesketch.prior import load_prior, make_tiny
from livesketch.prior.base import FlowSDSConfig, SDSConfig
from livesketch.prior.checkpoint import resolve_checkpoint
from livesketch.prior.family import family_of_listing
from livesketch.prior.loading import WAN_RESOLUTION, resolve_dtype
from livesketch.prior.recommended import family_settings, recommended
from livesketch.prior.wan_latents import causal_frame_count, encode_video, latent_frame_count, pad_frames
from livesketch.prior.wan_prior import WanPrior

SIDE = 32


@pytest.fixture(scope="module")
def wan_dir(tmp_path_factory):
    return make_tiny(tmp_path_factory.mktemp("wan") / "tiny-wan", family="wan")


@pytest.fixture(scope="module")
def modelscope_dir(tmp_path_factory):
    return make_tiny(tmp_path_factory.mktemp("ms") / "tiny")


@pytest.fixture(scope="module")
def prior(wan_dir) -> WanPrior:
    return load_prior(wan_dir, device="cpu", num_frames=8, resolution=(SIDE, SIDE))


def edited_scheduler(source, target, **changes):
    shutil.copytree(source, target)
    path = target / "scheduler" / "scheduler_config.json"
    config = json.loads(path.read_text()) | changes
    path.write_text(json.dumps(config))
    return target


def test_the_loader_tells_the_families_apart(wan_dir, modelscope_dir, prior):
    assert resolve_checkpoint(wan_dir, prefer_fp16=False).family == "wan"
    assert resolve_checkpoint(modelscope_dir, prefer_fp16=False).family == "modelscope"
    assert isinstance(prior, WanPrior) and prior.summary()["family"] == "wan"
    assert type(load_prior(modelscope_dir, device="cpu", num_frames=2)).__name__ == "DiffusersPrior"
    assert family_of_listing({"transformer/config.json", "vae/config.json"}).name == "wan"
    assert family_of_listing({"unet/config.json"}).name == "modelscope"


def test_a_v_prediction_text_to_video_folder_is_refused_in_one_line(modelscope_dir, tmp_path):
    folder = edited_scheduler(modelscope_dir, tmp_path / "v", prediction_type="v_prediction")
    with pytest.raises(PriorError, match="'v_prediction'.*epsilon-prediction SDS only") as info:
        load_prior(folder, device="cpu")
    assert "\n" not in str(info.value)


def test_a_wan_folder_must_be_flow_matching(wan_dir, tmp_path):
    folder = edited_scheduler(wan_dir, tmp_path / "eps", prediction_type="epsilon")
    with pytest.raises(PriorError, match="'epsilon'.*flow-matching SDS only") as info:
        resolve_checkpoint(folder, prefer_fp16=False)
    assert "\n" not in str(info.value)
    euler = tmp_path / "euler"
    edited_scheduler(wan_dir, euler)
    (euler / "scheduler" / "scheduler_config.json").write_text(
        json.dumps({"_class_name": "FlowMatchEulerDiscreteScheduler", "shift": 3.0, "num_train_timesteps": 1000})
    )
    assert resolve_checkpoint(euler, prefer_fp16=False).family == "wan"


def test_an_unknown_pipeline_and_a_partial_wan_folder_are_refused(wan_dir, tmp_path):
    other = tmp_path / "other"
    shutil.copytree(wan_dir, other)
    (other / "model_index.json").write_text(json.dumps({"_class_name": "FluxPipeline"}))
    with pytest.raises(PriorError, match="'FluxPipeline' checkpoint"):
        resolve_checkpoint(other, prefer_fp16=False)
    partial = tmp_path / "partial"
    shutil.copytree(wan_dir, partial)
    (partial / "tokenizer" / "tokenizer.json").unlink()
    with pytest.raises(PriorError, match="missing tokenizer/tokenizer.json"):
        resolve_checkpoint(partial, prefer_fp16=False)


def test_family_arguments_that_do_not_apply_are_refused(wan_dir, modelscope_dir):
    with pytest.raises(PriorError, match="flow-matching .*FlowSDSConfig"):
        load_prior(wan_dir, device="cpu", sds=SDSConfig())
    with pytest.raises(PriorError, match="epsilon-prediction .*sds=SDSConfig"):
        load_prior(modelscope_dir, device="cpu", sds=FlowSDSConfig())
    with pytest.raises(PriorError, match="causal VAE"):
        load_prior(wan_dir, device="cpu", encoder="taesd")
    with pytest.raises(PriorError, match="sds.shift"):
        load_prior(wan_dir, device="cpu", sds=FlowSDSConfig(shift=-1.0))


def test_precision_settings_and_resolution(wan_dir, tmp_path):
    """fp32 on the CPU; the family's settings (flow SDS, 480 x 480) under the folder's own (32 x 32)."""
    assert resolve_dtype("auto", torch.device("cpu"), "wan") == torch.float32
    loaded = load_prior(wan_dir, device="cpu", num_frames=4)
    assert loaded.resolution == (32, 32) and loaded.dtype == torch.float32
    assert loaded.sds == FlowSDSConfig(**family_settings("wan")["sds"])
    bare = tmp_path / "bare"
    shutil.copytree(wan_dir, bare)
    (bare / "livesketch.json").unlink()
    assert load_prior(bare, device="cpu", num_frames=4).resolution == WAN_RESOLUTION == (480, 480)
    assert recommended(bare)["animate"] == family_settings("wan")["animate"]
    assert recommended("Wan-AI/Wan2.1-T2V-1.3B-Diffusers")["animate"]["frames"] == 17
    assert recommended("ali-vilab/text-to-video-ms-1.7b")["animate"] == {}
    (bare / "livesketch.json").write_text(json.dumps({"prior": {"resolution": [32]}}))
    with pytest.raises(PriorError, match="prior.resolution"):
        load_prior(bare, device="cpu", num_frames=4)


def test_a_cached_wan_model_loads_offline_by_its_id(wan_dir, tmp_path, monkeypatch):
    from huggingface_hub import constants

    repo = tmp_path / "hub" / "models--Wan-AI--Tiny-Wan"
    commit = "0123456789abcdef0123456789abcdef01234567"
    shutil.copytree(wan_dir, repo / "snapshots" / commit)
    (repo / "refs").mkdir()
    (repo / "refs" / "main").write_text(commit)
    monkeypatch.setattr(constants, "HF_HUB_CACHE", str(tmp_path / "hub"))
    monkeypatch.setattr(constants, "HF_HUB_OFFLINE", True)
    checkpoint = resolve_checkpoint("Wan-AI/Tiny-Wan", prefer_fp16=True)
    assert checkpoint.family == "wan" and checkpoint.name == "Wan-AI/Tiny-Wan"
    with pytest.raises(PriorError, match="HF_HUB_OFFLINE"):
        resolve_checkpoint("Wan-AI/Not-Cached", prefer_fp16=True)


def test_frames_are_padded_cyclically_to_4k_plus_1_never_dropped():
    assert [causal_frame_count(f) for f in (1, 2, 5, 8, 16, 17, 24, 25)] == [1, 5, 5, 9, 17, 17, 25, 25]
    assert latent_frame_count(17) == 5 and latent_frame_count(25) == 7
    frames = torch.arange(10.0).reshape(10, 1)
    assert pad_frames(frames).flatten().tolist() == list(range(10)) + [0, 1, 2]
    eight = torch.arange(8.0).reshape(8, 1)
    assert pad_frames(eight).flatten().tolist() == list(range(8)) + [0]  # the loop closed
    seventeen = torch.arange(17.0).reshape(17, 1)
    assert pad_frames(seventeen) is seventeen


def test_every_frame_reaches_the_latents(prior):
    """Eight frames become nine (frame 0 again) and three latent frames; each frame has a gradient."""
    frames = torch.rand((8, 3, SIDE, SIDE), generator=torch.Generator().manual_seed(0), requires_grad=True)
    latents = prior.encode_frames(frames)
    assert latents.shape == (1, 4, 3, SIDE // 8, SIDE // 8)
    latents[:, :, -1].sum().backward()  # the last latent frame sees frames 5..8 (8 = frame 0 again)
    touched = frames.grad.flatten(1).abs().sum(1) > 0
    assert touched[[0, 5, 6, 7]].all()
    with pytest.raises(ValueError, match="4k \\+ 1"):
        encode_video(prior.vae, torch.zeros((1, 3, 16, SIDE, SIDE)))


def test_latents_are_normalised_as_diffusers_wan_video_to_video_pipeline_does(prior, wan_dir):
    """diffusers' own prepare_latents (encode, argmax, (z - mean) / std, scale_noise) against ours."""
    from diffusers import FlowMatchEulerDiscreteScheduler, WanVideoToVideoPipeline

    from livesketch.prior.flow_sds import noisy_latents

    scheduler = FlowMatchEulerDiscreteScheduler(shift=3.0)
    scheduler.set_timesteps(10)
    pipe = WanVideoToVideoPipeline(
        tokenizer=None, text_encoder=None, transformer=prior.transformer, vae=prior.vae, scheduler=scheduler
    )
    frames = torch.rand((8, 3, SIDE, SIDE), generator=torch.Generator().manual_seed(1))
    video = pad_frames(frames * 2 - 1).permute(1, 0, 2, 3).unsqueeze(0)
    index = 3
    with torch.no_grad():
        theirs = pipe.prepare_latents(
            video,
            height=SIDE,
            width=SIDE,
            num_channels_latents=4,
            dtype=torch.float32,
            device=torch.device("cpu"),
            generator=torch.Generator().manual_seed(7),
            timestep=scheduler.timesteps[index : index + 1],
        )
        ours = prior.encode_frames(frames)
    noise = torch.randn(ours.shape, generator=torch.Generator().manual_seed(7))
    torch.testing.assert_close(noisy_latents(ours, noise, scheduler.sigmas[index : index + 1]), theirs)
    stats = torch.tensor(prior.vae.config.latents_std)
    assert not torch.allclose(stats, torch.ones_like(stats))  # the tiny VAE's statistics are not the identity


def test_prompts_embed_as_wan_pipeline_and_the_text_encoder_is_released(wan_dir):
    from diffusers import WanPipeline

    loads, refs = [], []
    loaded = load_prior(wan_dir, device="cpu", num_frames=4, resolution=(SIDE, SIDE))
    load = loaded._load_text_encoder

    def counting():
        tokenizer, encoder = load()
        loads.append(1)
        refs.append(weakref.ref(encoder))
        return tokenizer, encoder

    loaded._load_text_encoder = counting
    embedding = loaded.encode_prompt("The cat is dancing.")
    assert loaded.encode_prompt("The cat is dancing.") is embedding and len(loads) == 1
    gc.collect()
    assert refs[0]() is None  # nothing holds the text encoder after the prompt is embedded
    pipe = WanPipeline.from_pretrained(wan_dir)
    cond, uncond = pipe.encode_prompt("The cat is dancing.", negative_prompt="", max_sequence_length=512)
    torch.testing.assert_close(embedding.cond, cond)
    torch.testing.assert_close(embedding.uncond, uncond)
    assert embedding.read.tokens == 9 and embedding.read.max_tokens == 512


def test_one_sds_step_passes_1000_s_and_reaches_the_frames(prior):
    seen = []
    original = prior.predict_velocity

    def recording(noisy, timesteps, embeddings):
        seen.append(timesteps.clone())
        return original(noisy, timesteps, embeddings)

    prior.predict_velocity = recording
    try:
        frames = torch.rand((8, 3, SIDE, SIDE), generator=torch.Generator().manual_seed(2), requires_grad=True)
        step = prior.sds_step(frames, prior.encode_prompt("a cat"), 30.0, torch.Generator().manual_seed(3))
        step.loss.backward()
    finally:
        del prior.predict_velocity
    assert 0 < step.sigma.item() < 1
    torch.testing.assert_close(seen[0], (1000 * step.sigma).expand(2))
    assert torch.isfinite(frames.grad).all() and frames.grad.abs().sum() > 0
    with pytest.raises(PriorError, match="loaded for 8 frames"):
        prior.sds_loss(frames[:4], prior.encode_prompt("a cat"), 30.0)


def test_encoder_gradients_for_some_frames_only_are_refused(prior):
    with prior.encoder_gradients(None):
        pass
    with pytest.raises(PriorError, match="encodes frames causally"):
        with prior.encoder_gradients(2):
            pass


def test_checkpointing_gives_the_same_gradient(wan_dir):
    grads = []
    for policy in ("on", "off"):
        loaded = load_prior(wan_dir, device="cpu", num_frames=5, resolution=(SIDE, SIDE), checkpointing=policy)
        frames = torch.rand((5, 3, SIDE, SIDE), generator=torch.Generator().manual_seed(4), requires_grad=True)
        loaded.sds_loss(frames, loaded.encode_prompt("a dog"), 10.0, torch.Generator().manual_seed(5)).backward()
        assert loaded.checkpointed == (policy == "on")
        grads.append(frames.grad)
    torch.testing.assert_close(grads[0], grads[1])


def test_the_chunk_by_chunk_checkpointed_encode_is_diffusers_encode(prior):
    """Recomputing one causal chunk at a time gives the latents and the gradient of the plain encode."""
    from livesketch.prior.wan_latents import chunked_posterior_mean, posterior_mean

    video = torch.rand((1, 3, 9, SIDE, SIDE), generator=torch.Generator().manual_seed(6)) * 2 - 1
    weight = torch.randn((1, 4, 3, SIDE // 8, SIDE // 8), generator=torch.Generator().manual_seed(7))
    weight[:, :, 0] = 0  # only the later latent frames: frame 0 is reached through the causal cache alone
    results = []
    for encode in (posterior_mean, chunked_posterior_mean):
        x = video.clone().requires_grad_(True)
        latents = encode(prior.vae, x)
        (latents * weight).sum().backward()
        results.append((latents.detach(), x.grad))
    torch.testing.assert_close(results[0][0], results[1][0])
    torch.testing.assert_close(results[0][1], results[1][1])
    assert results[1][1][:, :, 0].abs().sum() > 0
