"""The public Python API refuses bad arguments in one line, as the CLI does.

Fuzzing the API found 175 of 655 calls raising raw exceptions (TypeError, ValueError, OverflowError,
MemoryError, ZeroDivisionError, IndexError...), 64 of them with numbers of the right type: NaN
steps, 2**70 weights, ``Animation.resample(10**9)``, ``load_svg(..., canvas=0)``; ``--fps 1e308``
and ``--fps 1e-320`` passed validation and failed only when the finished run was saved. Every public
entry point now checks its arguments first (:mod:`livesketch.checks`, bounds in
:mod:`livesketch.limits`) and raises a one-line LiveSketchError; the fuzz below calls each with a few
hundred hostile values (seeded) and accepts only a success or such an error.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import random
import threading

import numpy as np
import pytest
import torch

import livesketch
from livesketch.cli import main
from livesketch.errors import AnimationError, LiveSketchError, PriorError, SketchError
from livesketch.limits import EXPORT_LIMITS, LIMITS
from livesketch.optim.config import AnimateConfig
from livesketch.optim.fit import FitConfig
from livesketch.prior.base import PromptEmbedding, SDSConfig

SQUARE = (
    '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 32 32">'
    '<path d="M8 8 L24 8 L24 24 L8 24 Z" stroke="black" stroke-width="2" fill="none"/></svg>'
)
#: the values every parameter is tried with: wrong types, NaN and infinities, signs, zero, huge
#: and tiny numbers, containers and booleans
HOSTILE = (
    None,
    "",
    "x",
    "nan",
    math.nan,
    math.inf,
    -math.inf,
    -1,
    0,
    2**70,
    -(2**70),
    10**9,
    1e308,
    1e-320,
    -1e308,
    [],
    [1, 2],
    {},
    True,
    False,
    b"x",
    object(),
)
SEED = 20240611


class FlatPrior:
    """A prior whose loss is the frames' mean: a step runs in milliseconds. Its ``name`` is a folder
    whose ``livesketch.json`` recommends a tiny run, so ``config=None`` stays cheap too."""

    def __init__(self, folder) -> None:
        folder.mkdir(exist_ok=True)
        settings = {"animate": {"steps": 1, "frames": 2, "size": 16, "device": "cpu", "augment": False}}
        (folder / "livesketch.json").write_text(json.dumps(settings))
        self.name = str(folder)
        self.resolution = (16, 16)

    def encode_prompt(self, prompt: str, negative_prompt: str = "") -> PromptEmbedding:
        return PromptEmbedding(cond=torch.ones(1, 1, 1), uncond=torch.zeros(1, 1, 1))

    def sds_loss(self, frames, prompt, guidance_scale, generator=None):
        return frames.mean()


class Untouchable:
    """A prior that fails the test if the run gets as far as using it."""

    name = "untouchable"
    resolution = (16, 16)

    def encode_prompt(self, prompt: str, negative_prompt: str = ""):
        raise AssertionError("the run started before its arguments were checked")

    def sds_loss(self, frames, prompt, guidance_scale, generator=None):
        raise AssertionError("the run started before its arguments were checked")


@pytest.fixture
def sketch():
    return livesketch.load_svg(SQUARE)


@pytest.fixture
def sandbox(tmp_path, monkeypatch):
    """Hostile path strings ("x", "nan") land in tmp_path; no prior is ever looked for online."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("LIVESKETCH_PRIOR", str(tmp_path / "no-such-prior"))
    monkeypatch.setattr("livesketch.prior.checkpoint.is_offline_mode", lambda: True)
    return tmp_path


def _outcome(call) -> str | None:
    """None when ``call()`` succeeds or raises a LiveSketchError of one line, else what it did."""
    try:
        call()
    except LiveSketchError as exc:
        text = str(exc)
        return None if text.strip() and "\n" not in text else f"a message that is not one line: {text!r}"
    except Exception as exc:  # noqa: BLE001 - any other exception is what this test looks for
        return f"{type(exc).__name__}: {str(exc)[:160]!r}"
    return None


def _cases(sane: dict, rng: random.Random, combos: int) -> list[dict]:
    """Each parameter of ``sane`` replaced by each hostile value, then ``combos`` random calls with
    two or three of them replaced at once."""
    cases = [{**sane, key: value} for key in sane for value in HOSTILE]
    for _ in range(combos):
        keys = rng.sample(sorted(sane), min(len(sane), rng.choice((2, 3))))
        cases.append({**sane, **{key: rng.choice(HOSTILE) for key in keys}})
    return cases


def _fuzz(name: str, call, sane: dict, *, combos: int = 60, skip=lambda args: False) -> list[str]:
    """The calls of ``call(**args)`` over :func:`_cases` that neither succeeded nor refused in one line."""
    failures = []
    for args in _cases(sane, random.Random(f"{SEED}-{name}"), combos):
        if skip(args):
            continue
        problem = _outcome(functools.partial(call, **args))
        if problem:
            changed = ", ".join(f"{k}={livesketch.checks.shown(v)}" for k, v in args.items() if v is not sane[k])
            failures.append(f"{name}({changed}): {problem}")
    return failures


def test_the_loaders_refuse_hostile_arguments_in_one_line(sandbox):
    sane = dict(source=SQUARE, canvas=256, max_bytes=5_000_000, max_elements=20_000)
    failures = _fuzz("load_svg", livesketch.load_svg, {**sane, "clip_edge": True, "time_budget_s": None})
    failures += _fuzz("load_animation", livesketch.load_animation, sane)
    assert failures == []


def test_sketches_and_animations_refuse_hostile_arguments_in_one_line(sandbox, sketch):
    strokes = [sketch.stroke_points(0).copy()]
    still = livesketch.static_animation(sketch, 2)
    failures = _fuzz(
        "Sketch.from_strokes",
        livesketch.Sketch.from_strokes,
        dict(strokes=strokes, closed=[True], width=3.0, color=(0.0, 0.0, 0.0), opacity=1.0, canvas=256),
    )
    failures += _fuzz("Sketch.with_points", sketch.with_points, dict(points=sketch.points))
    failures += _fuzz("static_animation", livesketch.static_animation, dict(sketch=sketch, num_frames=2))
    failures += _fuzz(
        "Animation", livesketch.Animation, dict(sketch=sketch, frames=still.frames, fps=8.0, info={"made": "here"})
    )
    assert failures == []


def test_animation_methods_refuse_hostile_arguments_in_one_line(sandbox, sketch):
    still = livesketch.static_animation(sketch, 2)
    calls = {
        "resample": (still.resample, dict(num_frames=4)),
        "frame_sketch": (still.frame_sketch, dict(i=1)),
        "frame_svg": (still.frame_svg, dict(i=0, precision=2)),
        "to_svg": (still.to_svg, dict(precision=2, calc_mode="linear")),
        "to_css_svg": (still.to_css_svg, dict(precision=2, calc_mode="discrete")),
        "to_lottie": (still.to_lottie, dict(precision=2, calc_mode="linear")),
        "write_svg": (still.write_svg, dict(path=sandbox / "a.svg", precision=2, calc_mode="linear")),
        "write_frames": (still.write_frames, dict(directory=sandbox / "frames", precision=2)),
        "write_gif": (still.write_gif, dict(path=sandbox / "a.gif", size=16)),
    }
    failures = []
    for name, (call, sane) in calls.items():
        failures += _fuzz(name, call, sane, combos=20)
    flags = dict(frames=False, gif=False, mp4=False, lottie=True, dotlottie=False, css=False)
    failures += _fuzz("save", still.save, dict(out_dir=sandbox / "out", **flags, size=16), combos=30)
    assert failures == []


def test_render_refuses_hostile_arguments_in_one_line(sketch):
    options = dict(supersample=1, softness=0.0, chunk=24, tile=4, tolerance=0.1, memory=1 << 30)
    sane = dict(sketch=sketch, points=None, size=16, alpha=False, **options)
    assert _fuzz("render", livesketch.render, sane) == []


@pytest.mark.parametrize("cls", [AnimateConfig, FitConfig])
def test_settings_refuse_hostile_values_in_one_line(cls):
    base = cls(device="cpu", frames=2)
    sane = {f.name: getattr(base, f.name) for f in dataclasses.fields(cls)}
    assert _fuzz(cls.__name__, lambda **kw: cls(**kw).validate(), sane, combos=150) == []


def test_animate_refuses_hostile_arguments_in_one_line(sandbox, sketch):
    sane = dict(
        sketch=sketch,
        prompt="the square turns",
        prior=FlatPrior(sandbox / "flat"),
        config=AnimateConfig(steps=1, frames=2, size=16, device="cpu", augment=False),
        callback=None,
        cancel=None,
        out_dir=None,
        resume=False,
        pause_at=None,
    )
    assert _fuzz("animate", livesketch.animate, sane, combos=40) == []


def test_fit_refuses_hostile_arguments_in_one_line(sandbox, sketch):
    reference = np.full((2, 16, 16, 3), 255, dtype=np.uint8)
    reference[1, 4:12, 4:12] = 0
    sane = dict(
        sketch=sketch,
        reference=reference,
        config=FitConfig(steps=1, frames=2, size=16, device="cpu"),
        callback=None,
        cancel=None,
        out_dir=None,
        resume=False,
        pause_at=None,
    )
    # FitConfig() itself is 300 steps at 256 px: a legitimate, long run
    assert _fuzz("fit", livesketch.fit, sane, combos=40, skip=lambda args: args["config"] is None) == []


def test_load_prior_refuses_hostile_arguments_before_looking_for_weights(sandbox, monkeypatch):
    def reached(name, prefer_fp16):
        raise PriorError("the arguments passed; the weights would be looked for now")

    monkeypatch.setattr("livesketch.prior.loading.resolve_checkpoint", reached)
    sane = dict(
        name_or_path="toy",
        device="cpu",
        num_frames=2,
        sds=SDSConfig(),
        dtype="auto",
        resolution=(16, 16),
        chunk_size=1,
        encoder="vae",
        checkpointing="auto",
    )
    assert _fuzz("load_prior", livesketch.load_prior, sane) == []
    for bad in (
        dict(sds=SDSConfig(t_min=math.nan)),
        dict(sds=SDSConfig(t_min=900, t_max=100)),
        dict(sds=SDSConfig(weighting=[])),
        dict(resolution=(16, 2**70)),
        dict(encoder=None),
    ):
        with pytest.raises(PriorError) as info:
            livesketch.load_prior(**{**sane, **bad})
        assert "looked for" not in str(info.value), bad


def _case(name: str, call, error: type[LiveSketchError]):
    return pytest.param(call, error, id=name)


@pytest.mark.parametrize(
    "call, error",
    [
        _case("nan-steps", lambda s: AnimateConfig(steps=math.nan, device="cpu").validate(), AnimationError),
        _case("fractional-steps", lambda s: AnimateConfig(steps=1.5, device="cpu").validate(), AnimationError),
        _case("huge-weight", lambda s: AnimateConfig(translation=2**70, device="cpu").validate(), AnimationError),
        _case(
            "inf-guidance", lambda s: AnimateConfig(guidance_local=math.inf, device="cpu").validate(), AnimationError
        ),
        _case("text-loop", lambda s: AnimateConfig(loop="no", device="cpu").validate(), AnimationError),
        _case("list-recipe", lambda s: AnimateConfig(recipe=[], device="cpu").validate(), AnimationError),
        _case("list-dtype", lambda s: AnimateConfig(dtype=[], device="cpu").validate(), AnimationError),
        _case("none-device", lambda s: AnimateConfig(device=None).validate(), AnimationError),
        _case("huge-device", lambda s: AnimateConfig(device=2**70).validate(), AnimationError),
        _case("huge-fps", lambda s: FitConfig(frames=2, fps=1e308, device="cpu").validate(), AnimationError),
        _case("denormal-fps", lambda s: FitConfig(frames=2, fps=1e-320, device="cpu").validate(), AnimationError),
        _case("text-levels", lambda s: FitConfig(frames=2, levels="5", device="cpu").validate(), AnimationError),
        _case("resample-a-billion", lambda s: livesketch.static_animation(s, 2).resample(10**9), AnimationError),
        _case(
            "resample-past-export-frames",
            lambda s: livesketch.static_animation(s, 2).resample(EXPORT_LIMITS.frames + 1),
            AnimationError,
        ),
        _case("static-a-billion", lambda s: livesketch.static_animation(s, 10**9), AnimationError),
        _case("static-of-text", lambda s: livesketch.static_animation("a sketch", 2), AnimationError),
        _case("none-fps", lambda s: livesketch.Animation(s, s.points[None], fps=None), AnimationError),
        _case("text-frames", lambda s: livesketch.Animation(s, "frames"), AnimationError),
        _case("denormal-frame-index", lambda s: livesketch.static_animation(s, 2).frame_svg(1e-320), AnimationError),
        _case("zero-canvas", lambda s: livesketch.load_svg(SQUARE, canvas=0), SketchError),
        _case("none-source", lambda s: livesketch.load_svg(None), SketchError),
        _case("text-max-elements", lambda s: livesketch.load_svg(SQUARE, max_elements="many"), SketchError),
        _case("text-colour", lambda s: livesketch.Sketch.from_strokes([s.stroke_points(0)], color="red"), SketchError),
        _case("nan-with-points", lambda s: s.with_points(s.points * math.nan), SketchError),
        _case("huge-render-size", lambda s: livesketch.render(s, size=10**9), SketchError),
        _case("huge-supersample", lambda s: livesketch.render(s, size=16, supersample=10**9), SketchError),
        _case("nan-points", lambda s: livesketch.render(s, s.points * math.nan, size=16), SketchError),
        _case("points-past-float32", lambda s: livesketch.render(s, s.points * 1e300, size=16), SketchError),
    ],
)
def test_the_reported_values_are_refused_in_one_line(sketch, call, error):
    with pytest.raises(error) as info:
        call(sketch)
    assert "\n" not in str(info.value) and str(info.value).strip()


def test_animate_checks_every_argument_before_any_work(sketch, monkeypatch):
    def loaded(source):
        raise AssertionError("the sketch was loaded before the arguments were checked")

    monkeypatch.setattr("livesketch.optim.animate.load_sketch", loaded)
    config = dict(steps=1, frames=2, size=16, device="cpu")
    for bad in (
        dict(config=AnimateConfig(**{**config, "steps": math.nan})),
        dict(config=AnimateConfig(**{**config, "translation": 2**70})),
        dict(config="fast"),
        dict(prompt=5),
        dict(prior=3.0),
        dict(callback="print"),
        dict(cancel="stop"),
        dict(out_dir=0),
        dict(resume="yes"),
        dict(pause_at=1.5),
    ):
        args = {"prompt": "the square turns", "prior": Untouchable(), "config": AnimateConfig(**config), **bad}
        with pytest.raises(LiveSketchError):
            livesketch.animate(SQUARE, **args)


def test_fit_checks_its_settings_before_the_reference_is_opened(sketch, monkeypatch):
    def opened(*args):
        raise AssertionError("the reference was read before the settings were checked")

    for name in ("frame_count", "load_reference", "load_sketch"):
        monkeypatch.setattr(f"livesketch.optim.fit.{name}", opened)
    for bad in (
        dict(config=FitConfig(steps=math.nan)),
        dict(config=FitConfig(fps=1e308)),
        dict(config=FitConfig(levels=2**70)),
        dict(config="fast"),
        dict(reference=None),
        dict(callback=1),
        dict(pause_at=-1),
    ):
        with pytest.raises(AnimationError):
            livesketch.fit(sketch, **{"reference": "ref.gif", **bad})


@pytest.mark.parametrize("fps", ["1e308", "1e-320", str(EXPORT_LIMITS.max_fps * 1.01), "-8"])
def test_the_cli_refuses_an_fps_no_export_plays_before_the_run(tmp_path, capsys, fps):
    sketch = tmp_path / "square.svg"
    sketch.write_text(SQUARE)
    out = tmp_path / "out"
    argv = ["fit", str(sketch), "--reference", str(sketch), "-o", str(out), "--frames", "2", "--size", "16"]
    assert main([*argv, "--steps", "1", "--device", "cpu", "--fps", fps]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("livesketch: error: fps must be a positive number") and "\n" not in err, err
    assert not out.exists()  # refused before the output folder is even made


@pytest.mark.parametrize("fps", [EXPORT_LIMITS.min_fps, EXPORT_LIMITS.max_fps])
def test_the_fps_bounds_are_what_every_export_writes(tmp_path, sketch, fps):
    FitConfig(frames=LIMITS.frames, fps=fps, device="cpu").validate()
    animation = livesketch.Animation(sketch, livesketch.static_animation(sketch, 2).frames, fps=fps)
    written = animation.save(tmp_path / "out", frames=True, gif=True, mp4=True, dotlottie=True, css=True, size=16)
    assert all(path.exists() for path in written.values())


def test_a_failed_write_is_one_line(tmp_path, sketch):
    still = livesketch.static_animation(sketch, 2)
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    for write in (
        lambda: still.write_svg(tmp_path),  # a folder where the file goes
        lambda: still.write_gif(blocker / "a.gif", size=16),  # a file where the folder goes
        lambda: still.save(blocker / "out", gif=False, mp4=False),
    ):
        with pytest.raises(AnimationError, match="cannot write") as info:
            write()
        assert "\n" not in str(info.value) and str(tmp_path) not in str(info.value)


def test_save_refuses_a_flag_that_is_not_true_or_false_before_writing(tmp_path, sketch):
    with pytest.raises(AnimationError, match="gif must be True or False"):
        livesketch.static_animation(sketch, 2).save(tmp_path / "out", gif="no", mp4=False, size=16)
    assert not (tmp_path / "out").exists()


def test_resample_and_static_animation_keep_within_the_point_budget(sketch, monkeypatch):
    small = dataclasses.replace(LIMITS, frame_points=10 * sketch.num_points)
    monkeypatch.setattr("livesketch.animation.LIMITS", small)
    still = livesketch.static_animation(sketch, 10)
    with pytest.raises(AnimationError, match="points"):
        still.resample(11)
    with pytest.raises(AnimationError, match="points"):
        livesketch.static_animation(sketch, 11)


def test_valid_edge_values_still_work(tmp_path, sketch):
    """The checks refuse only what cannot run: the bounds themselves and numpy's numbers pass."""
    AnimateConfig(
        steps=np.int64(LIMITS.steps),
        frames=LIMITS.frames,
        size=8,
        seed=0,
        fps=np.float32(8),
        translation=LIMITS.weight,
        lr_global=LIMITS.learning_rate,
        guidance_global=LIMITS.guidance,
        device="cpu",
    ).validate()
    assert livesketch.load_svg(SQUARE, canvas=LIMITS.canvas).canvas == LIMITS.canvas
    animation = livesketch.static_animation(sketch, np.int64(3)).resample(np.int32(6))
    assert animation.num_frames == 6 and animation.frame_sketch(-1).num_points == sketch.num_points
    image = livesketch.render(sketch, torch.as_tensor(animation.frames), size=16, supersample=16, tolerance=1e-320)
    assert image.shape == (6, 3, 16, 16)
    cancel = threading.Event()
    cancel.set()
    result = livesketch.animate(
        sketch,
        "the square turns",
        prior=FlatPrior(tmp_path / "flat"),
        config=None,
        cancel=cancel,
        pause_at=2**70,
    )
    assert result.info["cancelled"]
