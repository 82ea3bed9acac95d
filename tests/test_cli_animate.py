"""``livesketch animate`` and ``livesketch fit`` end to end, offline, with the tiny checkpoint."""

from __future__ import annotations

import json
import os
import signal
import time

import cairosvg
import imageio.v3 as iio
import numpy as np
import pytest
import torch
from conftest import FIGURE

import livesketch
from livesketch.cli import animate as cli_animate
from livesketch.cli import main
from livesketch.prior import make_tiny

OUTPUTS = ("animation.svg", "animation.json", "animation.gif", "animation.mp4", "run.json", "checkpoint.pt")


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    return make_tiny(tmp_path_factory.mktemp("tiny"))


@pytest.fixture(scope="module")
def sketch_path():
    return FIGURE


def test_animate_offline_with_the_tiny_prior_writes_everything(tiny, sketch_path, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("LIVESKETCH_PRIOR", str(tiny))  # the default prior comes from the environment
    out = tmp_path / "out"
    args = ["animate", str(sketch_path), "--prompt", "The cat is playing.", "-o", str(out), "--profile"]
    args += ["--steps", "20", "--frames", "8", "--size", "64", "--device", "cpu"]
    t0 = time.perf_counter()
    assert main(args) == 0
    print(f"\nlivesketch animate, 20 steps, 8 frames, 64x64, tiny prior: {time.perf_counter() - t0:.1f} s")
    for name in OUTPUTS:
        assert (out / name).stat().st_size > 0, name
    assert sorted(p.name for p in (out / "frames").iterdir()) == [f"frame_{i:03d}.svg" for i in range(8)]
    assert livesketch.load_animation(out / "animation.svg").num_frames == 8
    assert json.loads((out / "animation.json").read_text())["op"] == 8  # the Lottie beside it
    assert iio.imread(out / "animation.gif", index=None).shape[0] >= 8
    assert iio.imread(out / "animation.mp4", index=None, plugin="pyav" if _has_pyav() else None).shape[0] >= 8
    run = json.loads((out / "run.json").read_text())
    assert run["prior"] == str(tiny) and run["seed"] == 1000 and run["prompt"] == "The cat is playing."
    cfg = run["config"]
    for key in (
        "steps",
        "frames",
        "fps",
        "size",
        "seed",
        "motion",
        "lr_global",
        "guidance_local",
        "guidance_global",
        "translation",
        "rotation",
        "scale",
        "shear",
        "local",
        "global_path",
        "net",
        "loop",
        "augment",
        "device",
    ):
        assert key in cfg, key
    assert cfg["steps"] == 20 and cfg["frames"] == 8 and cfg["size"] == 64
    assert {"torch", "numpy", "diffusers", "transformers", "livesketch", "python"} <= set(run["versions"])
    assert len(run["loss"]["local"]) == len(run["loss"]["global"]) == 20
    mean = run["timings_ms"]["mean_per_step"]
    assert {"render", "encode", "prior", "backward", "step"} <= set(mean) and len(run["timings_ms"]["per_step"]) == 20
    assert all(v >= 0 for v in mean.values())
    assert run["steps_done"] == 20 and run["cancelled"] is False and run["resumed_from"] is None
    state = torch.load(out / "checkpoint.pt", weights_only=True)
    assert state["steps_done"] == 20

    # --resume with more steps continues from the checkpoint instead of starting over
    assert main(args[:-8] + ["--steps", "22", "--frames", "8", "--size", "64", "--device", "cpu", "--resume"]) == 0
    run = json.loads((out / "run.json").read_text())
    assert run["resumed_from"] == 20 and run["steps_done"] == 22 and len(run["loss"]["local"]) == 22
    assert "wrote" in capsys.readouterr().out


def _has_pyav() -> bool:
    try:
        import av  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--motion", "2"], "motion"),
        (["--prior", "/nonexistent/prior/folder"], "prior"),
        (["--frames", "0"], "frames"),
    ],
)
def test_animate_errors_exit_2_with_one_line(sketch_path, tmp_path, capsys, extra, needle, tiny):
    args = [
        "animate",
        str(sketch_path),
        "--prompt",
        "x",
        "-o",
        str(tmp_path / "o"),
        "--prior",
        str(tiny),
        "--steps",
        "1",
    ]
    assert main(args + extra) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("livesketch: error:") and "\n" not in err and needle in err.lower()
    assert "Traceback" not in err


def test_ablation_flags_are_exclusive(sketch_path, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main(["animate", str(sketch_path), "--prompt", "x", "-o", str(tmp_path), "--no-local", "--no-global"])
    assert exc.value.code == 2


def test_flags_reach_the_config(sketch_path, tmp_path, monkeypatch):
    seen = {}

    def fake_animate(sketch, prompt, *, prior, config, callback, cancel, out_dir, resume):
        seen.update(config=config, prior=prior, resume=resume)
        anim = livesketch.static_animation(livesketch.load_svg(sketch), config.frames)
        anim.info.update(cancelled=False, steps_done=0, wall_s=0.0, timings_ms={"mean_per_step": {}})
        return anim

    monkeypatch.setattr("livesketch.optim.animate.animate", fake_animate)
    # the settings are checked before the run starts, cuda:1 included: pretend to be a 2-GPU machine
    monkeypatch.setattr("torch.cuda.is_available", lambda: True)
    monkeypatch.setattr("torch.cuda.device_count", lambda: 2)
    args = [
        "animate",
        str(sketch_path),
        "--prompt",
        "x",
        "-o",
        str(tmp_path),
        "--prior",
        "p",
        "--recipe",
        "fast",
        "--no-net",
        "--loop",
        "--anchor",
        "first",
        "--no-augment",
        "--seed",
        "7",
        "--fps",
        "12",
        "--motion",
        "1",
        "--translation",
        "0.5",
        "--rotation",
        "0.02",
        "--scale",
        "0.1",
        "--shear",
        "0.2",
        "--checkpoint-every",
        "50",
        "--encoder",
        "taesd",
        "--checkpointing",
        "on",
        "--dtype",
        "bfloat16",
        "--device",
        "cuda:1",
    ]
    assert main(args) == 0
    c = seen["config"]
    assert (c.steps, c.net, c.loop, c.augment, c.seed, c.fps, c.motion, c.anchor) == (
        400,
        False,
        True,
        False,
        7,
        12.0,
        1.0,
        "first",
    )
    assert (c.recipe, c.encoder, c.checkpointing, c.dtype, c.device, c.profile) == (
        "fast",
        "taesd",
        "on",
        "bfloat16",
        "cuda:1",
        False,
    )
    assert (c.translation, c.rotation, c.scale, c.shear, c.checkpoint_every) == (0.5, 0.02, 0.1, 0.2, 50)
    assert seen["prior"] == "p" and seen["resume"] is False

    # with the toy prior and no flags, its recommended settings are the run's (the translation weight included)
    from livesketch.prior.recommended import recommended

    assert main(["animate", str(sketch_path), "--prompt", "x", "-o", str(tmp_path / "toy"), "--prior", "toy"]) == 0
    own, c = recommended("toy")["animate"], seen["config"]
    assert own and all(getattr(c, k) == v for k, v in own.items()), {k: getattr(c, k) for k in own}
    assert (
        main(
            [
                "animate",
                str(sketch_path),
                "--prompt",
                "x",
                "-o",
                str(tmp_path / "toy2"),
                "--prior",
                "toy",
                "--translation",
                "2",
            ]
        )
        == 0
    )
    assert seen["config"].translation == 2.0  # a flag given explicitly still wins
    assert (
        main(
            [
                "animate",
                str(sketch_path),
                "--prompt",
                "x",
                "-o",
                str(tmp_path / "toy3"),
                "--prior",
                "toy",
                "--anchor",
                "none",
            ]
        )
        == 0
    )
    assert seen["config"].anchor == "none"


def test_ctrl_c_saves_the_run_and_exits_130(tiny, sketch_path, tmp_path, monkeypatch, capsys):
    original = cli_animate._Bar.__call__

    def interrupt_at_3(self, progress):
        original(self, progress)
        if progress.step == 3:
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(cli_animate._Bar, "__call__", interrupt_at_3)
    before = signal.getsignal(signal.SIGINT)  # SIG_IGN when the suite runs in a background job
    out = tmp_path / "out"
    args = ["animate", str(sketch_path), "--prompt", "x", "-o", str(out), "--prior", str(tiny)]
    assert main(args + ["--steps", "10", "--frames", "4", "--size", "32", "--device", "cpu"]) == 130
    assert "--resume" in capsys.readouterr().err
    assert torch.load(out / "checkpoint.pt", weights_only=True)["steps_done"] == 3
    assert json.loads((out / "run.json").read_text())["cancelled"] is True
    assert signal.getsignal(signal.SIGINT) is before  # restored


def test_fit_command_follows_a_gif(sketch_path, tmp_path):
    sketch = livesketch.load_svg(sketch_path)
    frames = []
    for dx in (0.0, 4.0, 8.0, 12.0):
        anim = livesketch.Animation(sketch, (sketch.points + [dx, 0.0])[None])
        png = cairosvg.svg2png(
            bytestring=anim.frame_svg(0).encode(), output_width=64, output_height=64, background_color="white"
        )
        frames.append(iio.imread(png, extension=".png")[..., :3])
    iio.imwrite(tmp_path / "ref.gif", np.stack(frames), duration=125, loop=0)
    out = tmp_path / "fit"
    args = ["fit", str(sketch_path), "--reference", str(tmp_path / "ref.gif"), "-o", str(out)]
    assert main(args + ["--steps", "40", "--frames", "4", "--size", "64", "--device", "cpu"]) == 0
    for name in OUTPUTS:
        assert (out / name).exists(), name
    run = json.loads((out / "run.json").read_text())
    assert run["kind"] == "fit" and run["reference"]["frames"] == 4 and len(run["loss"]["image"]) == 40
    moved = np.array(run["global_transforms"]["translation"])[:, 0]
    assert moved[-1] - moved[0] > 4.0  # it follows the reference's rightward motion


def test_fit_makes_as_many_frames_as_a_12_frame_gif(sketch_path, tmp_path, capsys):
    sketch = livesketch.load_svg(sketch_path)
    frames = []
    for dx in range(12):
        anim = livesketch.Animation(sketch, (sketch.points + [dx, 0.0])[None])
        png = cairosvg.svg2png(
            bytestring=anim.frame_svg(0).encode(), output_width=32, output_height=32, background_color="white"
        )
        frames.append(iio.imread(png, extension=".png")[..., :3])
    iio.imwrite(tmp_path / "ref.gif", np.stack(frames), duration=125, loop=0)
    args = [
        "fit",
        str(sketch_path),
        "--reference",
        str(tmp_path / "ref.gif"),
        "--steps",
        "2",
        "--size",
        "32",
        "--device",
        "cpu",
    ]
    assert main(args + ["-o", str(tmp_path / "own")]) == 0
    assert "12 frames, the reference's own count" in capsys.readouterr().err
    assert livesketch.load_animation(tmp_path / "own" / "animation.svg").num_frames == 12
    assert main(args + ["-o", str(tmp_path / "told"), "--frames", "5"]) == 0
    assert livesketch.load_animation(tmp_path / "told" / "animation.svg").num_frames == 5


def test_a_prompt_past_77_tokens_runs_with_a_note_of_what_is_read(tiny, sketch_path, tmp_path, capsys):
    prompt = "The cat is playing " + "with a ball of wool on the rug by the fire " * 6 + "and sleeps."
    out = tmp_path / "long"
    args = ["animate", str(sketch_path), "--prompt", prompt, "-o", str(out), "--prior", str(tiny)]
    assert main(args + ["--steps", "2", "--frames", "2", "--size", "32", "--device", "cpu"]) == 0
    note = [line for line in capsys.readouterr().err.splitlines() if "note:" in line]
    assert len(note) == 1 and "the text encoder reads 77" in note[0] and "sleeps" not in note[0]
    run = json.loads((out / "run.json").read_text())
    assert run["prompt"] == prompt and run["prompt_used"].startswith("the cat is playing")


def test_the_toy_prior_says_what_it_understood_before_the_run_and_in_run_json(sketch_path, tmp_path, capsys):
    args = ["--prior", "toy", "--steps", "2", "--frames", "2", "--size", "32", "--device", "cpu"]
    out = tmp_path / "two"
    assert main(["animate", str(sketch_path), "--prompt", "A cat moving up and growing.", "-o", str(out), *args]) == 0
    err = capsys.readouterr().err
    note = "livesketch: note: Understood two motions: moving up and growing; this prior was taught one motion"
    assert err.startswith(note)  # before the run's progress bar
    assert json.loads((out / "run.json").read_text())["prompt_reading"] == {
        "motions": ["up", "growing"],
        "negated": [],
        "known": True,
    }
    out = tmp_path / "none"
    assert main(["animate", str(sketch_path), "--prompt", "A cat galloping.", "-o", str(out), *args]) == 0
    assert "note: This prior knows none of the phrases in the prompt; it knows: moving to the left," in (
        capsys.readouterr().err
    )
    reading = json.loads((out / "run.json").read_text())["prompt_reading"]
    assert reading == {"motions": [], "negated": [], "known": False}


def test_a_prior_without_a_vocabulary_says_nothing_of_the_prompt(tiny, sketch_path, tmp_path, capsys):
    out = tmp_path / "tiny"
    args = ["animate", str(sketch_path), "--prompt", "A cat galloping.", "-o", str(out), "--prior", str(tiny)]
    assert main(args + ["--steps", "2", "--frames", "2", "--size", "32", "--device", "cpu"]) == 0
    assert "note:" not in capsys.readouterr().err
    assert "prompt_reading" not in json.loads((out / "run.json").read_text())
    config = livesketch.AnimateConfig.for_prior("toy", steps=2, frames=2, size=32, device="cpu")
    animation = livesketch.animate(FIGURE, "A cat moving up.", prior="toy", config=config)
    assert animation.info["prompt_reading"]["motions"] == ["up"]
    assert livesketch.prompt_reading("A cat moving up.", "toy").sentence() == "Understood: moving up."
    assert livesketch.prompt_reading("A cat moving up.", str(tiny)) is None
