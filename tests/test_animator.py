"""The SDS loop, driven by a point-mass prior written here (its answer is known): it recovers a
global translation, respects the translation weight and the ablations, is deterministic, resumes
exactly, catches NaN, cancels, reports progress, and follows the learning-rate schedule."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from conftest import FIGURE

import livesketch
from livesketch.errors import AnimationError
from livesketch.field import DirectField, DisplacementField, count_parameters
from livesketch.optim.animate import animate
from livesketch.optim.checkpoint import CHECKPOINT
from livesketch.optim.config import AnimateConfig
from livesketch.optim.loop import Progress, run_passes
from livesketch.optim.passes import Pass
from livesketch.optim.schedule import lr_multiplier
from livesketch.prior.base import PromptEmbedding
from livesketch.raster import Rasterizer
from livesketch.sketch import Sketch

SIZE = 64
FRAMES = 6


def blur(x: torch.Tensor, sigma: float) -> torch.Tensor:
    r = int(math.ceil(3 * sigma))
    k = torch.exp(-0.5 * (torch.arange(-r, r + 1, dtype=x.dtype) / sigma) ** 2)
    k = (k / k.sum()).to(x.device)
    c = x.shape[1]
    x = F.conv2d(F.pad(x, (r, r, 0, 0), mode="replicate"), k.view(1, 1, 1, -1).expand(c, 1, 1, -1), groups=c)
    return F.conv2d(F.pad(x, (0, 0, r, r), mode="replicate"), k.view(1, 1, -1, 1).expand(c, 1, -1, 1), groups=c)


class PointMassPrior:
    """A video prior whose data distribution is ONE video, the target.

    Its ideal denoiser predicts the noise exactly for the target x*: eps_hat = (x_t - sqrt(ab) x*) /
    sqrt(1 - ab), so the SDS gradient w(t) (eps_hat - eps) = w(t) sqrt(ab / (1 - ab)) (x - x*) pulls
    the frames straight at the target, with a random timestep weight drawn from the generator. Its
    "encoder" is a blur (a smooth latent, as a VAE's), for reach. Guidance does nothing: with one
    video the conditional and unconditional predictions agree.
    """

    name = "point-mass"

    def __init__(
        self, target: torch.Tensor, sigma: float = 2.0, nan_at: int | None = None, grad_nan_at: int | None = None
    ):
        self.target = target
        self.resolution = tuple(target.shape[-2:])
        self.sigma = sigma
        self.nan_at = nan_at
        self.grad_nan_at = grad_nan_at
        self.calls = 0
        self.seen: list[torch.Tensor] = []
        self.guidance: list[float] = []

    def encode_prompt(self, prompt: str, negative_prompt: str = "") -> PromptEmbedding:
        return PromptEmbedding(cond=torch.ones(1, 1, 1), uncond=torch.zeros(1, 1, 1))

    def sds_loss(self, frames, prompt, guidance_scale, generator=None):
        self.calls += 1
        self.guidance.append(guidance_scale)
        z, z_star = blur(frames, self.sigma), blur(self.target.to(frames.device), self.sigma)
        t = int(torch.randint(50, 950, (1,), generator=generator))
        ab = math.cos(t / 1000 * math.pi / 2) ** 2
        noise = torch.randn(z.shape, generator=generator)
        noisy = math.sqrt(ab) * z.detach() + math.sqrt(1 - ab) * noise
        eps_hat = (noisy - math.sqrt(ab) * z_star) / math.sqrt(1 - ab)
        grad = (1 - ab) * (eps_hat - noise)
        loss = 0.5 * (z - (z - grad).detach()).pow(2).sum()
        if self.calls == self.nan_at:
            loss = loss * float("nan")
        if self.calls == self.grad_nan_at:
            loss = loss + torch.sqrt(frames - frames.detach()).sum()  # value unchanged, gradient inf
        return loss


@pytest.fixture(scope="module")
def sketch():
    return livesketch.load_svg(FIGURE)


def translated_target(sketch: Sketch, shifts: np.ndarray) -> torch.Tensor:
    points = torch.as_tensor(sketch.points[None] + shifts[:, None, :], dtype=torch.float32)
    return Rasterizer(sketch, size=SIZE)(points).detach()


SHIFTS = np.stack([np.linspace(-8.0, 8.0, FRAMES), np.full(FRAMES, 6.0)], axis=1)


def config(**kw) -> AnimateConfig:
    base = dict(
        steps=120, frames=FRAMES, size=SIZE, seed=3, augment=False, device="cpu", lr_global=1e-2, checkpoint_every=1000
    )
    base.update(kw)
    return AnimateConfig(**base)


def displacement(animation, sketch: Sketch) -> np.ndarray:
    """(F, 2) mean motion of each frame's points."""
    return (animation.frames - sketch.points[None]).mean(axis=1)


def test_global_path_recovers_a_known_translation(sketch):
    prior = PointMassPrior(translated_target(sketch, SHIFTS))
    # motion 0 = the fidelity end of the knob: the target needs no deformation
    anim = animate(sketch, "moves", prior=prior, config=config(motion=0.0))
    err = np.abs(displacement(anim, sketch) - SHIFTS).max()
    assert err < 2.0, f"recovered translation off by {err:.2f} px"
    assert prior.guidance[:2] == [30.0, 40.0]  # local pass then global pass, each its own guidance
    # the global path learned it: its translation alone is within 2 px per frame
    glob = np.array(anim.info["global_transforms"]["translation"])
    assert np.abs(glob - SHIFTS).max() < 2.0, glob


def test_translation_weight_zero_does_not_translate(sketch):
    prior = PointMassPrior(translated_target(sketch, SHIFTS))
    anim = animate(sketch, "moves", prior=prior, config=config(translation=0.0, steps=60))
    # rotation, scale and shear act about the centre and local offsets are mean-free: no translation
    assert np.abs(displacement(anim, sketch)).max() < 1e-3
    assert np.abs(anim.frames - sketch.points[None]).max() > 0.05  # it did optimise something


def test_without_global_path_the_motion_is_local_only(sketch):
    prior = PointMassPrior(translated_target(sketch, SHIFTS))
    anim = animate(sketch, "moves", prior=prior, config=config(global_path=False, steps=150))
    assert set(anim.info["loss"]) == {"local"} and prior.guidance == [30.0] * 150
    err = np.abs(displacement(anim, sketch) - SHIFTS).max()
    assert err < 2.0, f"local-only motion off by {err:.2f} px"


def short(**kw) -> AnimateConfig:
    return config(**{"steps": 6, "augment": True, **kw})


def test_same_seed_same_result_other_seed_differs(sketch):
    target = translated_target(sketch, SHIFTS)
    a = animate(sketch, "m", prior=PointMassPrior(target), config=short())
    b = animate(sketch, "m", prior=PointMassPrior(target), config=short())
    c = animate(sketch, "m", prior=PointMassPrior(target), config=short(seed=4))
    assert np.array_equal(a.frames, b.frames)
    assert a.info["loss"] == b.info["loss"]
    assert not np.array_equal(a.frames, c.frames)


def test_resume_after_interruption_equals_an_uninterrupted_run(sketch, tmp_path, monkeypatch):
    monkeypatch.setattr(livesketch.Animation, "save", lambda self, out, **kw: {})  # exports are tested elsewhere
    target = translated_target(sketch, SHIFTS)
    cfg = config(steps=10, augment=True, checkpoint_every=3)
    whole = animate(sketch, "m", prior=PointMassPrior(target), config=cfg, out_dir=tmp_path / "whole")
    cancel = threading.Event()
    seen: list[int] = []

    def stop_at_5(progress: Progress) -> None:
        seen.append(progress.step)
        if progress.step == 5:
            cancel.set()

    cfg_cb = config(steps=10, augment=True, checkpoint_every=3, preview_every=1)
    part = animate(
        sketch,
        "m",
        prior=PointMassPrior(target),
        config=cfg_cb,
        callback=stop_at_5,
        cancel=cancel,
        out_dir=tmp_path / "run",
    )
    assert part.info["cancelled"] is True and part.info["steps_done"] == 5 and seen == [1, 2, 3, 4, 5]
    state = torch.load(tmp_path / "run" / CHECKPOINT, weights_only=True)
    assert state["steps_done"] == 5  # the cancel wrote the state it stopped at
    resumed = animate(sketch, "m", prior=PointMassPrior(target), config=cfg_cb, out_dir=tmp_path / "run", resume=True)
    assert resumed.info["resumed_from"] == 5 and resumed.info["steps_done"] == 10 and not resumed.info["cancelled"]
    assert np.array_equal(resumed.frames, whole.frames)
    assert resumed.info["loss"] == whole.info["loss"]
    with pytest.raises(AnimationError, match="different settings"):
        animate(
            sketch, "other prompt", prior=PointMassPrior(target), config=cfg_cb, out_dir=tmp_path / "run", resume=True
        )


@pytest.mark.parametrize("kind", ["loss", "gradient"])
def test_nan_stops_with_a_clear_error_and_keeps_the_last_good_checkpoint(sketch, tmp_path, kind):
    target = translated_target(sketch, SHIFTS)
    # two passes per step: call 15 is the local pass of step 8
    prior = PointMassPrior(target, **({"nan_at": 15} if kind == "loss" else {"grad_nan_at": 15}))
    with pytest.raises(AnimationError) as err:
        animate(sketch, "m", prior=prior, config=config(steps=12, checkpoint_every=5), out_dir=tmp_path)
    message = str(err.value)
    assert "\n" not in message and "step 8" in message and f"local {kind}" in message and "step 5" in message
    state = torch.load(tmp_path / CHECKPOINT, weights_only=True)
    assert state["steps_done"] == 5
    assert all(torch.isfinite(v).all() for v in state["field"].values())


def test_cancel_before_start_returns_the_still_sketch(sketch):
    cancel = threading.Event()
    cancel.set()
    anim = animate(sketch, "m", prior=PointMassPrior(translated_target(sketch, SHIFTS)), config=short(), cancel=cancel)
    assert anim.info["cancelled"] and anim.info["steps_done"] == 0
    assert np.allclose(anim.frames, sketch.points[None], atol=1e-4)


def test_progress_callback_every_n_steps(sketch):
    got: list[Progress] = []
    animate(
        sketch,
        "m",
        prior=PointMassPrior(translated_target(sketch, SHIFTS)),
        config=short(steps=7, preview_every=3),
        callback=got.append,
    )
    assert [p.step for p in got] == [3, 6, 7]
    assert all(p.total == 7 and math.isfinite(p.loss) and p.eta_s >= 0 for p in got)
    assert got[-1].eta_s == 0
    per_step = got[-1].animation.info["timings_ms"]["per_step"]
    for p in got:  # the time left is this run's own median step time times the steps left
        assert p.measured == p.step
        assert p.step_s == pytest.approx(float(np.median(per_step[: p.step])) / 1000.0)
        assert p.eta_s == pytest.approx(p.step_s * (p.total - p.step))
    assert isinstance(got[0].animation, livesketch.Animation) and got[0].animation.frames.shape == (
        FRAMES,
        sketch.num_points,
        2,
    )


def test_ablations(sketch):
    target = translated_target(sketch, SHIFTS)
    direct = animate(sketch, "m", prior=PointMassPrior(target), config=short(net=False))
    assert direct.info["field"]["type"] == "DirectField" and set(direct.info["loss"]) == {"local"}
    assert direct.info["field"]["parameters"] == FRAMES * sketch.num_points * 2
    assert np.abs(direct.frames - sketch.points[None]).max() > 0.1
    prior = PointMassPrior(target)
    no_local = animate(sketch, "m", prior=prior, config=short(local=False))
    assert set(no_local.info["loss"]) == {"global"} and prior.guidance == [40.0] * 6
    for bad in (dict(net=False, local=False), dict(local=False, global_path=False), dict(motion=1.5), dict(steps=0)):
        with pytest.raises(AnimationError):
            animate(sketch, "m", prior=PointMassPrior(target), config=short(**bad))
    with pytest.raises(AnimationError, match="prompt"):
        animate(sketch, "  ", prior=PointMassPrior(target), config=short())


def test_a_300_stroke_sketch_animates(sketch):
    rng = np.random.default_rng(0)
    big = Sketch.from_strokes(list(rng.uniform(20, 236, size=(300, 1, 2)) + rng.normal(0, 8, size=(300, 4, 2))))
    target = Rasterizer(big, size=SIZE)(torch.as_tensor(big.points, dtype=torch.float32).expand(4, -1, -1)).detach()
    anim = animate(big, "m", prior=PointMassPrior(target), config=short(frames=4, steps=2))
    assert anim.frames.shape == (4, 1200, 2)
    assert anim.info["field"]["parameters"] == count_parameters(
        DisplacementField(sketch.points, sketch.centre(), 256, 24)
    )


def test_loop_shows_the_prior_the_seam(sketch):
    # frames that differ from the start (a per-frame shift), a pass that records what the loss sees
    field = DirectField(sketch.points, sketch.centre(), 256, FRAMES)
    with torch.no_grad():
        field.offsets.copy_(torch.as_tensor(SHIFTS, dtype=torch.float32)[:, None, :].expand(-1, sketch.num_points, -1))
    seen: list[torch.Tensor] = []

    def record(frames: torch.Tensor, step: int) -> torch.Tensor:
        seen.append(frames.detach().clone())
        return frames.sum() * 0.0

    cfg = config(steps=8, loop=True)
    run_passes(
        sketch,
        field,
        [Pass("local", [([field.offsets], 0.0)], record, roll=True)],
        cfg,
        fingerprint={},
        info={},
        generators={"augment": torch.Generator().manual_seed(0)},
    )
    rendered = Rasterizer(sketch, size=SIZE)(field().detach())
    shifts = []
    for frames in seen:
        match = [k for k in range(FRAMES) if torch.allclose(frames, torch.roll(rendered, k, dims=0), atol=1e-6)]
        assert match, "the prior must see a circular shift of the video"
        shifts.append(match[0])
    assert len(set(shifts)) > 1 and any(k != 0 for k in shifts)


def test_lr_schedule():
    # VectorFusion's, for the paper's 1000 steps: warm-up over 100 steps, then 0.4 ** (s / 1000)
    for s in (0, 10, 50, 100, 500, 999):
        ref = (0.1 + 0.9 * math.sin(math.pi / 2 * min(s / 100, 1))) * 0.4 ** (s / 1000)
        assert lr_multiplier(s, 1000) == pytest.approx(ref, rel=1e-12)
    assert lr_multiplier(0, 500) == pytest.approx(0.1)
    assert lr_multiplier(50, 500) == pytest.approx(0.4**0.1)  # the warm-up is a tenth of the run
    values = [lr_multiplier(s, 20) for s in range(20)]
    assert values[0] < values[1] < values[2] and all(a > b for a, b in zip(values[2:], values[3:]))


def test_loop_applies_the_schedule_and_adam_settings(sketch, tmp_path, monkeypatch):
    monkeypatch.setattr(livesketch.Animation, "save", lambda self, out, **kw: {})
    cfg = short(steps=5, lr_local=2e-3)
    animate(sketch, "m", prior=PointMassPrior(translated_target(sketch, SHIFTS)), config=cfg, out_dir=tmp_path)
    state = torch.load(tmp_path / CHECKPOINT, weights_only=True)
    local, glob = (opt["param_groups"][0] for opt in state["optimizers"])
    assert local["lr"] == pytest.approx(2e-3 * lr_multiplier(4, 5)) and glob["lr"] == pytest.approx(
        cfg.lr_global * lr_multiplier(4, 5)
    )
    assert tuple(local["betas"]) == (0.9, 0.9) and local["eps"] == 1e-6
    assert AnimateConfig().local_lr() == pytest.approx(1e-3 * 5**0.5)
    assert AnimateConfig(motion=1.0).local_lr() == pytest.approx(5e-3) and AnimateConfig(
        motion=0.0
    ).local_lr() == pytest.approx(1e-3)
    assert (
        AnimateConfig(recipe="fast").steps == 400
        and AnimateConfig().steps == 1000
        and AnimateConfig(steps=7).steps == 7
    )


def test_loop_option_wires_periodic_frames_and_shifted_passes(sketch, monkeypatch):
    captured = {}

    def capture(sketch_, field, passes, settings, **kw):
        captured.update(field=field, passes=passes)
        return "ran"

    monkeypatch.setattr("livesketch.optim.animate.run_passes", capture)
    target = translated_target(sketch, SHIFTS)
    assert animate(sketch, "m", prior=PointMassPrior(target), config=short(loop=True)) == "ran"
    assert captured["field"].loop and all(p.roll for p in captured["passes"])
    animate(sketch, "m", prior=PointMassPrior(target), config=short())
    assert not captured["field"].loop and not any(p.roll for p in captured["passes"])
