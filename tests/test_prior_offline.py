"""Finding checkpoints: the Hugging Face cache first, a fast one-line error when weights can't be had.

The CLI tests run ``livesketch`` in a subprocess with an empty HF_HOME, as a user on a machine
without the weights would. "No network" is made certain on any machine by pointing HF_ENDPOINT at a
closed local port, so the test can never start a multi-GB download on a CI box that is online.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from livesketch.errors import PriorError
from livesketch.prior import make_tiny
from livesketch.prior.checkpoint import choose_weights, resolve_checkpoint

MODEL = "damo-vilab/text-to-video-ms-1.7b"


def run_cli(args: list[str], env: dict[str, str]) -> subprocess.CompletedProcess:
    """``python -m livesketch ARGS`` with only ``env``'s HF_/LIVESKETCH_ variables; a hang fails it
    (the timeout is a guard against waiting on the network, not a speed check)."""
    full_env = {k: v for k, v in os.environ.items() if not k.startswith(("HF_", "LIVESKETCH_"))} | env
    return subprocess.run(
        [sys.executable, "-m", "livesketch", *args], env=full_env, capture_output=True, text=True, timeout=120
    )


def assert_one_line_offline_error(result: subprocess.CompletedProcess, only_line: bool = True) -> None:
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    errors = [line for line in lines if line.startswith("livesketch: error:")]
    assert len(errors) == 1 and errors == lines[-1:], result.stderr
    if only_line:
        assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    assert MODEL in lines[-1]
    assert "--prior /path/to/folder" in lines[-1] and "LIVESKETCH_PRIOR" in lines[-1]
    assert "--prior toy" in lines[-1]  # what works offline


@pytest.fixture(scope="module")
def tiny_dir(tmp_path_factory):
    return make_tiny(tmp_path_factory.mktemp("tiny") / "ckpt")


def test_offline_and_not_cached_cli_error(tmp_path):
    result = run_cli(["prior", "check", MODEL], {"HF_HUB_OFFLINE": "1", "HF_HOME": str(tmp_path / "hf")})
    assert_one_line_offline_error(result)
    assert "HF_HUB_OFFLINE" in result.stderr


def test_no_network_and_not_cached_cli_error(tmp_path):
    env = {"HF_HOME": str(tmp_path / "hf"), "HF_ENDPOINT": "http://127.0.0.1:9"}
    result = run_cli(["prior", "check", MODEL], env)
    assert_one_line_offline_error(result)
    assert "cannot reach the Hugging Face Hub" in result.stderr


def test_offline_error_through_animate(tmp_path):
    sketch = tmp_path / "s.svg"
    sketch.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256">'
        '<path d="M 20 20 C 60 40 100 80 200 200" stroke="black" stroke-width="3" fill="none"/></svg>'
    )
    result = run_cli(
        ["animate", str(sketch), "--prompt", "a line waving", "--prior", MODEL, "--out", str(tmp_path / "out")],
        {"HF_HUB_OFFLINE": "1", "HF_HOME": str(tmp_path / "hf")},
    )
    # animate may have drawn its progress bar on stderr before loading the prior
    assert_one_line_offline_error(result, only_line=False)


def test_a_cached_model_loads_offline_by_its_id(tmp_path, tiny_dir):
    """A snapshot in the HF cache layout (refs/main -> snapshots/<commit>) is found with no network."""
    repo = tmp_path / "hf" / "hub" / "models--someone--tiny-t2v"
    commit = "0123456789abcdef0123456789abcdef01234567"
    shutil.copytree(tiny_dir, repo / "snapshots" / commit)
    (repo / "refs").mkdir()
    (repo / "refs" / "main").write_text(commit)
    env = {"HF_HUB_OFFLINE": "1", "HF_HOME": str(tmp_path / "hf")}
    result = run_cli(["prior", "check", "someone/tiny-t2v", "--device", "cpu"], env)
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout.strip().splitlines()[-1])
    assert summary["name"] == "someone/tiny-t2v" and summary["resolution"] == [64, 64]


def test_local_folder_errors(tmp_path, tiny_dir):
    with pytest.raises(PriorError, match="does not exist"):
        resolve_checkpoint(tmp_path / "missing", prefer_fp16=False)
    with pytest.raises(PriorError, match="does not exist"):
        resolve_checkpoint("./no/such/folder", prefer_fp16=False)
    with pytest.raises(PriorError, match="is a file"):
        resolve_checkpoint(tiny_dir / "model_index.json", prefer_fp16=False)
    broken = tmp_path / "broken"
    shutil.copytree(tiny_dir, broken)
    (broken / "unet" / "diffusion_pytorch_model.safetensors").unlink()
    with pytest.raises(PriorError, match="not a diffusers text-to-video checkpoint") as info:
        resolve_checkpoint(broken, prefer_fp16=False)
    assert "\n" not in str(info.value)
    checkpoint = resolve_checkpoint(tiny_dir, prefer_fp16=True)
    assert checkpoint.folder == tiny_dir and checkpoint.variants == {"unet": None, "vae": None, "text_encoder": None}


def test_a_folder_of_links_to_component_folders_is_a_checkpoint(tmp_path, tiny_dir):
    """A model folder put together from links (to a download or a cache snapshot) loads as a copy does."""
    linked = tmp_path / "linked"
    linked.mkdir()
    for part in tiny_dir.iterdir():
        (linked / part.name).symlink_to(part, target_is_directory=part.is_dir())
    checkpoint = resolve_checkpoint(linked, prefer_fp16=False)
    assert checkpoint.folder == linked and set(checkpoint.variants) == {"unet", "vae", "text_encoder"}


# What the ModelScope repo holds (weights in four forms, plus original checkpoints it never needs).
MODELSCOPE_FILES = [
    "model_index.json",
    "VQGAN_autoencoder.pth",
    "text2video_pytorch_model.pth",
    *(f"unet/diffusion_pytorch_model{v}.{ext}" for v in ("", ".fp16") for ext in ("bin", "safetensors")),
    *(f"vae/diffusion_pytorch_model{v}.{ext}" for v in ("", ".fp16") for ext in ("bin", "safetensors")),
    *(
        f"text_encoder/{n}{v}.{ext}"
        for n, ext in (("pytorch_model", "bin"), ("model", "safetensors"))
        for v in ("", ".fp16")
    ),
    "unet/config.json",
    "vae/config.json",
    "text_encoder/config.json",
]


def test_weight_choice_prefers_the_wanted_precision_and_safetensors():
    gpu = choose_weights(MODELSCOPE_FILES, prefer_fp16=True)
    assert gpu["unet"] == ("fp16", "safetensors", ["unet/diffusion_pytorch_model.fp16.safetensors"])
    assert gpu["text_encoder"] == ("fp16", "safetensors", ["text_encoder/model.fp16.safetensors"])
    cpu = choose_weights(MODELSCOPE_FILES, prefer_fp16=False)
    assert cpu["vae"] == (None, "safetensors", ["vae/diffusion_pytorch_model.safetensors"])
    # only pickled fp32 weights (older repos): taken even when fp16 is wanted
    old = ["unet/diffusion_pytorch_model.bin", "vae/diffusion_pytorch_model.bin", "text_encoder/pytorch_model.bin"]
    assert choose_weights(old, prefer_fp16=True)["unet"] == (None, "bin", ["unet/diffusion_pytorch_model.bin"])
    assert choose_weights(old[1:], prefer_fp16=True) is None  # no UNet weights at all


@pytest.mark.parametrize("shard", ["{}.fp16-{:05d}-of-00002.safetensors", "{}-{:05d}-of-00002.fp16.safetensors"])
@pytest.mark.parametrize("index", ["{}.safetensors.index.fp16.json", "{}.safetensors.fp16.index.json"])
def test_sharded_fp16_weights_are_one_fp16_group_in_both_namings(shard, index):
    """Today's diffusers/transformers naming (``x.fp16-00001-of-00002``) and the legacy one."""
    files = []
    for net, stem in (
        ("unet", "diffusion_pytorch_model"),
        ("vae", "diffusion_pytorch_model"),
        ("text_encoder", "model"),
    ):
        files += [f"{net}/{index.format(stem)}"] + [f"{net}/{shard.format(stem, i)}" for i in (1, 2)]
        files += [f"{net}/{stem}.safetensors"]  # a full-precision single file beside them
    for net, (variant, fmt, paths) in choose_weights(files, prefer_fp16=True).items():
        assert variant == "fp16" and fmt == "safetensors" and len(paths) == 3, (net, paths)
    for net, (variant, _, paths) in choose_weights(files, prefer_fp16=False).items():
        assert variant is None and len(paths) == 1, (net, paths)
