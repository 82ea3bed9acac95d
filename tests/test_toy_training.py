"""The toy prior's training script: the anchored target, a tiny two-stage run, and the stage files that reproduce
the shipped prior.

The shipped weights take an hour to train; these checks run the same code at a few steps so that
the script that reproduces the checkpoint cannot rot: it writes the TextToVideoSD layout that
``load_prior`` reads, records its settings, and ``--init`` continues from a folder it wrote.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import pytest
import torch

from livesketch.cli import main
from livesketch.prior import load_prior
from livesketch.prior.toy import toy_folder
from livesketch.prior.toy.train import TrainConfig, _anchor, train_toy
from livesketch.prior.toy.world import WorldConfig


def test_an_anchored_target_is_the_epsilon_of_the_moving_clip():
    gen = torch.Generator().manual_seed(0)
    z = torch.randn(64, 4, 8, 3, 3, generator=gen)
    noise = torch.randn(z.shape, generator=gen)
    alpha_bar = torch.rand(64, generator=gen) * 0.9 + 0.05
    start, target = _anchor(z, noise, alpha_bar, 0.5, gen)
    a = alpha_bar[:, None, None, None, None]
    noisy = a.sqrt() * start + (1 - a).sqrt() * noise
    x0 = (noisy - (1 - a).sqrt() * target) / a.sqrt()  # what the target tells the UNet the clean clip is
    torch.testing.assert_close(x0, z, rtol=1e-4, atol=1e-4)
    still = (start == start[:, :, :1]).flatten(1).all(1)  # every frame equal to the first
    moving = (start == z).flatten(1).all(1)
    assert bool((still | moving).all()) and 16 < int(still.sum()) < 48  # about half are anchored
    held = [any(torch.equal(start[i, :, 0], z[i, :, k]) for k in range(8)) for i in range(64) if still[i]]
    assert all(held)  # the held frame is one of the clip's own
    start, _ = _anchor(z, noise, alpha_bar, 0.5, gen, held="first")
    still = (start == start[:, :, :1]).flatten(1).all(1)
    assert 16 < int(still.sum()) < 48 and all(
        torch.equal(start[i], z[i, :, :1].expand_as(z[i])) for i in range(64) if still[i]
    )  # frame 0 held
    start, _ = _anchor(z, noise, alpha_bar, 0.5, gen, held="middle")
    still = [i for i in range(64) if (start[i] == start[i, :, :1]).all() and not torch.equal(start[i], z[i])]
    held = [next(k for k in range(8) if torch.equal(start[i, :, 0], z[i, :, k])) for i in still]
    assert set(held) == {3, 4}  # one of the two middle frames of eight, both drawn


def test_a_tiny_run_and_its_continuation_load_as_priors(tmp_path):
    world = WorldConfig(frames=4, size=32, resolution=32)
    first = train_toy(
        tmp_path / "a",
        TrainConfig(steps=2, clips=18, batch=2, vae_steps=2, vae_batch=4, save_every=100, world=world),
        progress=False,
    )
    record = json.loads((first / "training.json").read_text())
    assert record["steps_done"] == 2 and "init" not in record
    assert load_prior(str(first), device="cpu", num_frames=4).resolution == (32, 32)

    before = (first / "unet" / "diffusion_pytorch_model.safetensors").read_bytes()
    second = train_toy(
        tmp_path / "b",
        TrainConfig(
            steps=3,
            clips=18,
            batch=2,
            seed=1,
            init=str(first),
            anchor_share=0.5,
            text_probe_weight=0.1,
            motion_weights={"left": 3.0},
            save_every=100,
            world=world,
        ),
        progress=False,
    )
    record = json.loads((second / "training.json").read_text())
    assert record["steps_done"] == 3 and record["init"]["steps_done"] == 2  # the chain is recorded
    written = "".join(f.read_text() for f in second.rglob("*.json"))
    assert str(tmp_path) not in written and record["config"]["init"] == "a"  # no machine paths
    assert (second / "unet" / "diffusion_pytorch_model.safetensors").read_bytes() != before  # it trained
    curves = json.loads((second / "loss.json").read_text())
    assert len(curves["unet"]) == 2  # stage one's curve, then stage two's (25 steps a point)
    assert load_prior(str(second), device="cpu", num_frames=4).resolution == (32, 32)


def test_unknown_motion_weights_and_a_bad_init_folder_are_one_line_errors(tmp_path, capsys):
    assert main(["prior", "train-toy", str(tmp_path / "out"), "--init", str(tmp_path)]) == 2
    assert "not a folder written by" in capsys.readouterr().err
    bad = tmp_path / "bad.json"
    bad.write_text('{"config": {"stepz": 3}}')
    assert main(["prior", "train-toy", str(tmp_path / "out"), "--config", str(bad)]) == 2
    assert "unknown training setting 'stepz'" in capsys.readouterr().err
    bad.write_text("[1, 2")
    assert main(["prior", "train-toy", str(tmp_path / "out"), "--config", str(bad)]) == 2
    assert "cannot read" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown motion 'sideways'"):
        train_toy(
            tmp_path / "c",
            TrainConfig(
                steps=1,
                clips=9,
                batch=2,
                vae_steps=1,
                vae_batch=2,
                motion_weights={"sideways": 2.0},
                world=WorldConfig(frames=4, size=32),
            ),
            progress=False,
        )


STAGES = Path(__file__).resolve().parents[1] / "research" / "toy_stages"


def test_the_stage_files_are_the_settings_the_shipped_weights_record():
    """research/toy_stages/stage1..N.json, given to ``train-toy --config`` in turn (each ``--init`` the
    last), are the settings each stage of the shipped prior recorded in its training.json (a field
    added after a stage was trained takes its default, which keeps the earlier behaviour)."""
    record = json.loads((toy_folder() / "training.json").read_text(encoding="utf-8"))
    chain = []
    while True:
        chain.append(record["config"])
        if "init" not in record:
            break
        record = record["init"]
    chain.reverse()
    files = sorted(STAGES.glob("stage*.json"), key=lambda f: int(f.stem[len("stage") :]))
    assert [f.name for f in files] == [f"stage{i}.json" for i in range(1, len(files) + 1)]
    assert len(files) >= len(chain)  # a later stage's file may wait for its training
    for recorded, path in zip(chain, files):
        config = asdict(TrainConfig.from_dict(json.loads(path.read_text(encoding="utf-8"))["config"]))
        config = json.loads(json.dumps(config))
        for key, value in recorded.items():
            if key == "init":
                continue
            if key == "world":
                assert {k: config["world"][k] for k in value} == value, path.name
            else:
                assert config[key] == value, (path.name, key)


def test_stage_seven_continues_the_shipped_prior_on_all_fifteen_motions(tmp_path):
    """stage7.json's settings, shrunk to 15 clips and 2 steps, continue the shipped weights: its
    world draws the fifteen motions, its weights name them, and the folder records the fifteen
    phrases as its vocabulary."""
    from dataclasses import replace

    from livesketch.prior.toy.world import MOTIONS

    settings = json.loads((STAGES / "stage7.json").read_text(encoding="utf-8"))["config"]
    config = TrainConfig.from_dict(settings)
    assert config.world.motions == tuple(MOTIONS) and set(config.motion_weights) == set(MOTIONS)
    smoke = replace(config, steps=2, clips=15, batch=2, save_every=100, init=str(toy_folder()))
    out = train_toy(tmp_path / "stage7", smoke, progress=False)
    record = json.loads((out / "training.json").read_text())
    assert record["vocabulary"] == MOTIONS and record["steps_done"] == 2 and record["init"]["steps_done"] == 1000
    assert load_prior(str(out), device="cpu", num_frames=8).resolution == (32, 32)
