"""The tiny checkpoint round trip: make-tiny, load by path through load_prior, SDS steps on CPU."""

from __future__ import annotations

import gc
import json
import shutil
import weakref

import pytest
import torch

from livesketch.cli import main
from livesketch.errors import PriorError
from livesketch.prior import DiffusersPrior, Prior, load_prior, make_tiny
from livesketch.prior.sds import SDSConfig

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def tiny_dir(tmp_path_factory):
    directory = tmp_path_factory.mktemp("tiny") / "ckpt"
    assert main(["prior", "make-tiny", str(directory)]) == 0
    return directory


@pytest.fixture(scope="module")
def prior(tiny_dir) -> DiffusersPrior:
    return load_prior(tiny_dir, device="cpu", num_frames=4)


def test_make_tiny_writes_a_diffusers_text_to_video_checkpoint(tiny_dir):
    index = json.loads((tiny_dir / "model_index.json").read_text())
    assert index["_class_name"] == "TextToVideoSDPipeline"
    assert index["unet"] == ["diffusers", "UNet3DConditionModel"]
    assert index["text_encoder"] == ["transformers", "CLIPTextModel"]
    assert index["tokenizer"] == ["transformers", "CLIPTokenizer"]
    for name in (
        "unet/config.json",
        "vae/config.json",
        "text_encoder/config.json",
        "scheduler/scheduler_config.json",
        "tokenizer/vocab.json",
        "tokenizer/merges.txt",
    ):
        assert (tiny_dir / name).is_file(), name
    # diffusers' own pipeline reads it as it reads ModelScope
    from diffusers import TextToVideoSDPipeline

    pipe = TextToVideoSDPipeline.from_pretrained(tiny_dir)
    assert type(pipe.unet).__name__ == "UNet3DConditionModel" and type(pipe.vae).__name__ == "AutoencoderKL"


def test_make_tiny_is_seeded(tmp_path, tiny_dir):
    weights = "unet/diffusion_pytorch_model.safetensors"
    again = make_tiny(tmp_path / "same")
    other = make_tiny(tmp_path / "other", seed=1)
    assert (again / weights).read_bytes() == (tiny_dir / weights).read_bytes()
    assert (other / weights).read_bytes() != (tiny_dir / weights).read_bytes()


def test_load_by_path_gives_a_prior(prior, tiny_dir):
    assert isinstance(prior, Prior)
    assert prior.name == str(tiny_dir)
    assert prior.resolution == (64, 64)
    assert prior.device.type == "cpu" and prior.dtype == torch.float32
    assert all(type(p).__name__ == "AttnProcessor2_0" for p in prior.unet.attn_processors.values())


def test_one_sds_step_on_cpu(prior):
    embedding = prior.encode_prompt("a cat dancing")
    frames = torch.rand(4, 3, 64, 64, requires_grad=True)
    calls = {"unet": 0, "encoder": 0}
    hooks = [
        module.register_forward_pre_hook(lambda *_, key=key: calls.__setitem__(key, calls[key] + 1))
        for key, module in (("unet", prior.unet), ("encoder", prior.vae.encoder))
    ]
    try:
        loss = prior.sds_loss(frames, embedding, 30.0, torch.Generator().manual_seed(0))
        loss.backward()
    finally:
        for hook in hooks:
            hook.remove()
    assert loss.dim() == 0 and torch.isfinite(loss)
    assert frames.grad is not None and torch.isfinite(frames.grad).all() and frames.grad.abs().sum() > 0
    # the UNet and VAE are frozen: the gradient went through the encoder to the frames only
    assert all(p.grad is None and not p.requires_grad for p in prior.unet.parameters())
    assert all(p.grad is None for p in prior.vae.parameters())
    # the work of a step (its speed: `livesketch bench sds`): the UNet once on [uncond, cond] (once
    # per sample when saving memory), the 4 frames' encoder once (plus its recomputation when checkpointed)
    saving = prior.checkpointed
    assert calls == {"unet": 2 if saving else 1, "encoder": 2 if saving else 1}


def test_frames_of_another_size_are_resized(prior):
    embedding = prior.encode_prompt("a cat dancing")
    frames = torch.rand(4, 3, 96, 96, requires_grad=True)
    prior.sds_loss(frames, embedding, 7.5).backward()
    assert frames.grad.shape == (4, 3, 96, 96) and frames.grad.abs().sum() > 0


def test_prompts_are_cached_and_the_text_encoder_freed(prior, monkeypatch):
    loader, encoders = prior._load_text_encoder, []

    def spy():
        tokenizer, encoder = loader()
        encoders.append(weakref.ref(encoder))
        return tokenizer, encoder

    monkeypatch.setattr(prior, "_load_text_encoder", spy)
    first = prior.encode_prompt("a horse galloping")
    assert prior.encode_prompt("a horse galloping") is first
    assert first.cond.shape == (1, 77, 32) and first.uncond.shape == (1, 77, 32)
    other = prior.encode_prompt("a bird flying")
    assert not torch.allclose(first.cond, other.cond)
    torch.testing.assert_close(first.uncond, other.uncond)  # both use the empty prompt
    negative = prior.encode_prompt("a bird flying", negative_prompt="blurry")
    assert not torch.allclose(negative.uncond, other.uncond)
    gc.collect()
    assert len(encoders) == 3  # loaded once per new prompt pair, never kept
    assert all(ref() is None for ref in encoders)


def test_gradient_reaches_frames_through_the_vae_encoder(prior, monkeypatch):
    """With an exact point-mass UNet, d loss/d frames = J_encoder^T w(t)(eps_hat - eps)."""
    gen = torch.Generator().manual_seed(3)
    target = torch.randn(1, 4, 4, 8, 8, generator=gen)
    ab_all = prior.scheduler.alphas_cumprod

    def point_mass(noisy, t, embeddings):
        ab = ab_all[t].reshape(-1, 1, 1, 1, 1)
        return (noisy - ab.sqrt() * target) / (1 - ab).sqrt()

    monkeypatch.setattr(prior, "predict_noise", point_mass)
    frames = torch.rand(4, 3, 64, 64, generator=gen, requires_grad=True)
    embedding = prior.encode_prompt("a cat dancing")
    step = prior.sds_step(frames, embedding, 20.0, torch.Generator().manual_seed(11))
    step.loss.backward()

    ab = float(ab_all[int(step.timestep)])
    # the same generator seed gives the same posterior sample as inside the step
    latents = prior.encode_frames(frames, torch.Generator().manual_seed(11))
    by_hand = (1 - ab) * (ab / (1 - ab)) ** 0.5 * (latents.detach() - target)
    torch.testing.assert_close(step.gradient, by_hand, rtol=1e-3, atol=1e-5)
    (expected,) = torch.autograd.grad(latents, frames, grad_outputs=by_hand)
    torch.testing.assert_close(frames.grad, expected, rtol=1e-3, atol=1e-7)


def test_wrong_frame_count_is_a_prior_error(prior):
    with pytest.raises(PriorError, match="4 frames"):
        prior.sds_loss(torch.rand(3, 3, 64, 64), prior.encode_prompt("x"), 7.5)


def test_bfloat16_letterboxed_prior(tiny_dir):
    """dtype and resolution options: bf16 weights, a ZeroScope-like wide canvas (latents 8x14)."""
    wide = load_prior(
        tiny_dir,
        device="cpu",
        num_frames=2,
        dtype="bfloat16",
        resolution=(64, 112),
        sds=SDSConfig(t_min=100, t_max=200),
        chunk_size=1,
    )
    assert wide.dtype == torch.bfloat16 and wide.resolution == (64, 112) and wide.sds.t_max == 200
    frames = torch.rand(2, 3, 64, 64, requires_grad=True)
    step = wide.sds_step(frames, wide.encode_prompt("a boat"), 7.5, torch.Generator().manual_seed(0))
    step.loss.backward()
    assert step.gradient.shape == (1, 4, 2, 8, 14)
    assert 100 <= int(step.timestep) < 200
    assert frames.grad.dtype == torch.float32 and torch.isfinite(frames.grad).all()


def test_a_zeroscope_folder_scores_on_its_wide_canvas(tiny_dir, tmp_path):
    """ZeroScope keeps ModelScope's configs; its 576x320 canvas is known by name (folder or Hub id)."""
    folder = tmp_path / "zeroscope_v2_576w"
    shutil.copytree(tiny_dir, folder)
    zeroscope = load_prior(folder, device="cpu", num_frames=2)
    assert zeroscope.resolution == (320, 576)
    frames = torch.rand(2, 3, 64, 64, requires_grad=True)
    step = zeroscope.sds_step(frames, zeroscope.encode_prompt("a boat"), 7.5)
    step.loss.backward()
    assert step.gradient.shape == (1, 4, 2, 40, 72) and frames.grad.abs().sum() > 0


def test_default_prior_comes_from_the_environment(tiny_dir, monkeypatch):
    monkeypatch.setenv("LIVESKETCH_PRIOR", str(tiny_dir))
    assert load_prior(device="cpu").name == str(tiny_dir)


def test_prior_check_prints_one_json_line(tiny_dir, capsys):
    assert main(["prior", "check", str(tiny_dir), "--device", "cpu"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    summary = json.loads(lines[0])
    assert summary["resolution"] == [64, 64] and summary["device"] == "cpu"
    assert summary["text_embedding"] == [77, 32]
    assert summary["parameters"]["unet"] == sum(p.numel() for p in load_prior(tiny_dir, device="cpu").unet.parameters())


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"device": "cuda:0"} if not torch.cuda.is_available() else {"device": "nonsense"}, "device|CUDA"),
        ({"dtype": "float8"}, "dtype"),
    ],
)
def test_bad_device_or_dtype_is_a_prior_error(tiny_dir, kwargs, message):
    with pytest.raises(PriorError, match=message):
        load_prior(tiny_dir, **kwargs)


@pytest.mark.parametrize(
    "damage", ["unet/diffusion_pytorch_model.safetensors", "vae/config.json", "text_encoder/model.safetensors"]
)
def test_damaged_checkpoint_is_a_one_line_prior_error(tiny_dir, tmp_path, damage):
    broken = tmp_path / "broken"
    shutil.copytree(tiny_dir, broken)
    path = broken / damage
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(PriorError, match="damaged") as info:
        load_prior(broken, device="cpu").encode_prompt("x")  # the text encoder loads on first use
    assert "\n" not in str(info.value) and damage.split("/")[0] in str(info.value)
