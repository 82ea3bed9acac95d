"""Scenes of several groups: a field per group, a view and a prompt per group, batched scoring,
and the CLI, API and batch lines that ask for it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

import livesketch
from livesketch.batch.jobs import JobsFileError, load_jobs
from livesketch.bench.scenes import compose
from livesketch.cli import main
from livesketch.errors import AnimationError
from livesketch.field import GroupedField
from livesketch.optim.animate import animate
from livesketch.optim.config import AnimateConfig
from livesketch.optim.passes import build_field
from livesketch.optim.views import SceneViews
from livesketch.prior.base import PromptEmbedding, batched_sds_loss
from livesketch.raster import Rasterizer

EXAMPLES = Path(__file__).resolve().parents[1] / "livesketch" / "examples"
FRAMES = 6


@pytest.fixture(scope="module")
def scene() -> livesketch.Sketch:
    cat, fish = (livesketch.load_svg(EXAMPLES / f"{n}.svg") for n in ("cat", "fish"))
    return compose(cat, fish, ("cat", "fish"))


class DirectionPrior:
    """A prior whose score pulls the ink's centre across each clip: prompts with "left" towards
    smaller x over the frames, with "right" towards larger x, any other prompt nowhere. It records
    every clip it scores and the prompt it scored it against."""

    name = "direction"
    resolution = (48, 48)

    def __init__(self) -> None:
        self.seen: list[tuple[str, torch.Tensor]] = []

    def encode_prompt(self, prompt: str, negative_prompt: str = "") -> PromptEmbedding:
        sign = -1.0 if "left" in prompt else 1.0 if "right" in prompt else 0.0
        embedding = PromptEmbedding(cond=torch.full((1, 1, 1), sign), uncond=torch.zeros(1, 1, 1))
        embedding.text = prompt
        return embedding

    def sds_loss(self, frames, prompt, guidance_scale, generator=None):
        self.seen.append((prompt.text, frames.detach()))
        ink = 1.0 - frames.mean(dim=1)
        xs = torch.linspace(0.0, 1.0, frames.shape[-1])
        centre = (ink * xs).sum(dim=(1, 2)) / ink.sum(dim=(1, 2)).clamp_min(1e-6)
        ramp = torch.linspace(-1.0, 1.0, len(frames))
        return -float(prompt.cond) * 200.0 * (ramp * centre).sum()


def config(**kw) -> AnimateConfig:
    base = dict(
        steps=40, frames=FRAMES, size=48, seed=3, augment=False, device="cpu", lr_global=1e-2, checkpoint_every=1000
    )
    return AnimateConfig(**(base | kw))


def own(animation, name: str) -> np.ndarray:
    sketch = animation.sketch
    strokes = dict(sketch.groups())[name]
    return animation.frames[:, sketch.point_index(strokes)]


def shift_x(points: np.ndarray) -> float:
    return float(points[-1, :, 0].mean() - points[0, :, 0].mean())


def test_each_group_follows_its_own_prompt(scene, one_torch_thread):
    prior = DirectionPrior()
    result = animate(
        scene, None, groups={"cat": "cat moving left", "fish": "fish moving right"}, prior=prior, config=config()
    )
    assert shift_x(own(result, "cat")) < -3 and shift_x(own(result, "fish")) > 3
    assert [p for p, _ in prior.seen[:2]] == ["cat moving left", "fish moving right"]
    assert result.info["groups"] == [
        {"id": "cat", "strokes": 19, "prompt": "cat moving left"},
        {"id": "fish", "strokes": 7, "prompt": "fish moving right"},
    ]
    assert [g["id"] for g in result.info["group_motion"]] == ["cat", "fish"]
    assert set(result.info["group_transforms"]) == {"cat", "fish"}


def test_a_group_without_a_prompt_follows_the_scene_or_stays_as_drawn(scene, one_torch_thread):
    prior = DirectionPrior()
    alone = animate(scene, None, groups={"cat": "cat moving left"}, prior=prior, config=config(steps=5))
    assert np.array_equal(own(alone, "fish"), np.repeat(own(alone, "fish")[:1], FRAMES, axis=0))
    assert np.array_equal(own(alone, "fish")[0], scene.points[scene.point_index(dict(scene.groups())["fish"])])
    assert {p for p, _ in prior.seen} == {"cat moving left"}
    assert alone.info["groups"][1] == {"id": "fish", "strokes": 7, "prompt": None}
    prior = DirectionPrior()
    both = animate(scene, "all moving right", groups={"cat": "cat moving left"}, prior=prior, config=config())
    assert [p for p, _ in prior.seen[:2]] == ["cat moving left", "all moving right"]
    assert shift_x(own(both, "fish")) > 3 and shift_x(own(both, "cat")) < -3


def test_the_scene_view_adds_the_scene_prompt_at_its_weight(scene, one_torch_thread):
    prior = DirectionPrior()
    result = animate(
        scene, "a scene", groups={"cat": "cat moving left"}, prior=prior, config=config(steps=1, scene_weight=0.5)
    )
    assert [p for p, _ in prior.seen[:3]] == ["cat moving left", "a scene", "a scene"]
    assert result.info["scene_views"] == [
        {"name": "cat", "weight": 1.0},
        {"name": "fish", "weight": 1.0},
        {"name": "scene", "weight": 0.5},
    ]


def ink_box(frame: torch.Tensor) -> tuple[float, float]:
    cols = torch.nonzero((1.0 - frame.mean(dim=0)).amax(dim=0) > 0.2).flatten()
    return float(cols.min()), float(cols.max())


def test_a_group_is_seen_alone_cropped_to_its_box(scene):
    strokes = dict(scene.groups())
    views = SceneViews(scene, [("fish", strokes["fish"], "p")], None, size=64)
    points = torch.as_tensor(scene.points, dtype=torch.float32)[None].expand(FRAMES, -1, -1)
    clip = views(points)
    assert clip.shape == (1, FRAMES, 3, 64, 64)
    lo, hi = ink_box(clip[0, 0])
    assert (hi - lo) / 64 == pytest.approx(0.6, abs=0.05)  # the fish fills 60 % of its view
    full = SceneViews(scene, [("fish", strokes["fish"], "p")], None, size=64, crop=False)(points)
    assert ink_box(full[0, 0])[0] > 32  # uncropped, the fish alone stays in the right half
    context = SceneViews(scene, [("cat", strokes["cat"], "p")], None, size=64, view="context", crop=False)
    assert torch.allclose(context(points)[0], Rasterizer(scene, size=64)(points))  # the whole scene around it


def test_a_context_view_gives_no_gradient_to_the_other_groups(scene):
    strokes = dict(scene.groups())
    views = SceneViews(scene, [("cat", strokes["cat"], "p")], None, size=64, view="context", crop=False)
    points = torch.as_tensor(scene.points, dtype=torch.float32)[None].repeat(2, 1, 1).requires_grad_(True)
    (1.0 - views(points)).sum().backward()
    fish = scene.point_index(strokes["fish"])
    cat = scene.point_index(strokes["cat"])
    assert points.grad[:, fish].abs().sum() == 0 and points.grad[:, cat].abs().sum() > 0


def test_the_grouped_field_moves_each_group_by_its_own_parameters(scene):
    strokes = dict(scene.groups())
    cat, fish = (scene.point_index(strokes[n]) for n in ("cat", "fish"))
    field = build_field(scene, config(), [("cat", cat)])
    assert isinstance(field, GroupedField) and field.names == ["cat"]
    with torch.no_grad():
        for p in field.fields[0].parameters():
            p.add_(0.05 * torch.randn_like(p))
        out = field()
        assert torch.equal(
            out[:, fish], torch.as_tensor(scene.points[fish], dtype=torch.float32).expand(FRAMES, -1, -1)
        )
        assert torch.allclose(out[:, cat], field.fields[0]())
    single = build_field(scene.subsketch(strokes["cat"]), config())
    grouped = build_field(scene, config(), [("cat", cat)])
    assert all(torch.equal(a, b) for a, b in zip(single.state_dict().values(), grouped.fields[0].state_dict().values()))


class BatchCounting(DirectionPrior):
    """The direction prior with a batched call, counting calls."""

    def __init__(self) -> None:
        super().__init__()
        self.batches: list[int] = []

    def sds_loss_batch(self, clips, prompts, guidance_scale, weights, generator=None):
        self.batches.append(len(clips))
        return sum(w * self.sds_loss(c, p, guidance_scale) for c, p, w in zip(clips, prompts, weights))


def test_every_view_of_a_step_goes_to_the_prior_in_one_call(scene, one_torch_thread):
    prior = BatchCounting()
    animate(scene, "s", groups={"cat": "left", "fish": "right"}, prior=prior, config=config(steps=2, scene_weight=1.0))
    assert prior.batches == [3, 3, 3, 3]  # two passes a step (the paper's recipe), three views each
    clips = torch.rand(2, FRAMES, 3, 8, 8)
    plain = DirectionPrior()
    prompts = [plain.encode_prompt("left"), plain.encode_prompt("right")]
    expected = plain.sds_loss(clips[0], prompts[0], 1.0) + 0.5 * plain.sds_loss(clips[1], prompts[1], 1.0)
    assert torch.allclose(batched_sds_loss(plain, clips, prompts, 1.0, [1.0, 0.5]), expected)


def test_the_diffusers_batch_of_one_clip_is_the_plain_score():
    from livesketch.prior import load_prior

    prior = load_prior("toy", device="cpu", num_frames=8)
    clip = torch.rand(8, 3, 64, 64, requires_grad=True)
    embedding = prior.encode_prompt("A cat moving to the left.")
    plain = prior.sds_loss(clip, embedding, 30.0, generator=torch.Generator().manual_seed(4))
    (grad_plain,) = torch.autograd.grad(plain, clip)
    batch = prior.sds_loss_batch(clip[None], [embedding], 30.0, [1.0], generator=torch.Generator().manual_seed(4))
    (grad_batch,) = torch.autograd.grad(batch, clip)
    assert torch.allclose(plain, batch) and torch.allclose(grad_plain, grad_batch)
    two = prior.sds_loss_batch(torch.stack([clip, clip]), [embedding] * 2, 30.0, [1.0, 0.0])
    assert torch.isfinite(two)


def test_unknown_or_malformed_groups_are_one_line_errors(scene):
    with pytest.raises(AnimationError, match=r"no group 'dog'; its groups are cat, fish$"):
        animate(scene, None, groups={"dog": "a dog"}, prior=DirectionPrior(), config=config(steps=1))
    flat = livesketch.load_svg(EXAMPLES / "cat.svg")
    with pytest.raises(AnimationError, match="it has no groups"):
        animate(flat, None, groups={"cat": "a cat"}, prior=DirectionPrior(), config=config(steps=1))
    for bad in ({"cat": ""}, {"cat": 3}, ["cat"]):
        with pytest.raises(AnimationError):
            animate(scene, None, groups=bad, prior=DirectionPrior(), config=config(steps=1))
    with pytest.raises(AnimationError, match="prompt is empty"):
        animate(scene, None, prior=DirectionPrior(), config=config(steps=1))


def test_a_key_may_be_the_text_the_name_was_sanitised_from(one_torch_thread):
    svg = (
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">'
        '<g id="Big cat"><path d="M 10 10 L 30 40" stroke="black"/></g>'
        '<g id="mouse"><path d="M 70 10 L 80 40" stroke="black"/></g></svg>'
    )
    result = animate(svg, None, groups={"Big cat": "left"}, prior=DirectionPrior(), config=config(steps=1))
    assert result.info["groups"][0] == {"id": "Big-cat", "strokes": 1, "prompt": "left"}


def write_scene(scene, path: Path) -> Path:
    path.write_text(livesketch.static_animation(scene, 1).frame_svg(0))
    return path


def test_cli_animates_a_scene_by_groups_with_the_toy_prior(scene, tmp_path, capsys, one_torch_thread):
    svg = write_scene(scene, tmp_path / "scene.svg")
    out = tmp_path / "out"
    code = main(
        [
            "animate",
            str(svg),
            "--group",
            "cat=A cat moving to the left.",
            "--prior",
            "toy",
            "--steps",
            "2",
            "-o",
            str(out),
        ]
    )
    assert code == 0, capsys.readouterr().err
    run = json.loads((out / "run.json").read_text())
    assert run["groups"] == [
        {"id": "cat", "strokes": 19, "prompt": "A cat moving to the left."},
        {"id": "fish", "strokes": 7, "prompt": None},
    ]
    text = (out / "animation.svg").read_text()
    assert text.count('<g id="cat">') == 1 and text.count('<g id="fish">') == 1
    assert [layer["nm"] for layer in json.loads((out / "animation.json").read_text())["layers"]] == ["fish", "cat"]
    assert '<g id="fish">' in (out / "frames" / "frame_000.svg").read_text()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--group", "dog=a dog"], "no group 'dog'; its groups are cat, fish"),
        (["--group", "cat"], "--group takes ID=PROMPT"),
        (["--group", "cat=a", "--group", "cat=b"], "the same group twice"),
        ([], "give --prompt"),
    ],
)
def test_cli_refuses_bad_groups_in_one_line(scene, tmp_path, capsys, argv, message):
    svg = write_scene(scene, tmp_path / "scene.svg")
    code = main(["animate", str(svg), *argv, "--prior", "toy", "--steps", "1", "-o", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1


def test_cli_groups_auto_names_the_objects(scene, tmp_path, capsys, one_torch_thread):
    flat = scene.with_groups([], np.full(scene.num_strokes, -1))
    svg = write_scene(flat, tmp_path / "flat.svg")
    code = main(
        ["animate", str(svg), "--groups", "auto", "--group", "object-2=A fish moving up.", "--prior", "toy",
         "--steps", "1", "-o", str(tmp_path / "out")]
    )  # fmt: skip
    assert code == 0
    run = json.loads((tmp_path / "out" / "run.json").read_text())
    assert [(g["id"], g["prompt"]) for g in run["groups"]] == [("object-1", None), ("object-2", "A fish moving up.")]


def test_batch_lines_take_groups(scene, tmp_path):
    svg = write_scene(scene, tmp_path / "scene.svg")
    jobs = tmp_path / "jobs.jsonl"
    jobs.write_text(
        json.dumps({"sketch": "scene.svg", "groups": {"cat": "A cat moving up."}, "prior": "toy"})
        + "\n"
        + json.dumps({"sketch": "scene.svg", "prompt": "p", "groups": {"cat": "A cat moving down."}, "prior": "toy"})
        + "\n"
    )
    first, second = load_jobs(jobs)
    assert first.groups == {"cat": "A cat moving up."} and first.prompt == ""
    assert first.fingerprint() != second.fingerprint()
    for bad in ({}, {"cat": ""}, ["cat"], {f"g{k}": "p" for k in range(100)}):
        jobs.write_text(json.dumps({"sketch": "scene.svg", "groups": bad, "prior": "toy"}) + "\n")
        with pytest.raises(JobsFileError, match="groups"):
            load_jobs(jobs)
    assert svg.exists()


def test_a_paused_scene_resumes_as_if_it_never_stopped(scene, tmp_path, one_torch_thread):
    groups = {"cat": "cat moving left", "fish": "fish moving right"}
    whole = animate(scene, None, groups=groups, prior=DirectionPrior(), config=config(steps=4))
    out = tmp_path / "run"
    paused = animate(
        scene, None, groups=groups, prior=DirectionPrior(), config=config(steps=4), out_dir=out, pause_at=2
    )
    assert paused.info["paused"]
    resumed = animate(
        scene, None, groups=groups, prior=DirectionPrior(), config=config(steps=4), out_dir=out, resume=True
    )
    assert resumed.info["resumed_from"] == 2
    np.testing.assert_array_equal(resumed.frames, whole.frames)
    other = {"cat": "cat moving right", "fish": "fish moving right"}
    with pytest.raises(AnimationError):  # another group prompt is another run: its checkpoint is not taken
        animate(scene, None, groups=other, prior=DirectionPrior(), config=config(steps=4), out_dir=out, resume=True)
