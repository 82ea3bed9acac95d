"""The toy prior and the motion classification of ``livesketch bench follow``.

* The world's own motions (``world.motion_points``), written to an animated SVG and read back, are
  classified as what they are: the classifier and the clip generator agree.
* The toy prior loads by name with its recommended settings, and those become the defaults.
* End to end (text -> text encoder -> UNet3D -> guidance -> SDS -> VAE encoder -> rasterizer ->
  field): two example sketches animated with the toy prior under "moving to the left / right"
  and "staying still", one of them also under "moving up" and "rotating clockwise", measured from
  the animation's control points.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import livesketch
from livesketch.bench.follow import measure, measure_svg
from livesketch.metrics.motion_classes import rigid_motion as classify
from livesketch.optim.animate import animate
from livesketch.optim.config import AnimateConfig
from livesketch.prior import load_prior
from livesketch.prior.recommended import recommended
from livesketch.prior.toy import TOY, toy_folder, vocabulary
from livesketch.prior.toy.world import CANVAS, POSED_AT, SUBJECTS, TEMPLATES, WorldConfig, caption, motion_points

EXAMPLES = Path(livesketch.__file__).parent / "examples"
SKETCHES = ("bird.svg", "cat.svg")
MOTIONS = ("left", "right", "up", "still")
#: the sketch "moving up" is checked on (the other is told only left, right and still, to keep the
#: suite's time; both went up in every measurement, 0.43 and 0.47 of the side)
UP = "bird.svg"
#: "right" must end further right than "left", and "up" higher than where it started, by this
#: share of the canvas side (measured at the recommended 100 steps, two threads: right - left 1.08
#: for bird, 0.86 for cat; up 0.43 and 0.47; before the mean-pose anchor 0.72, 0.88, 0.46, 0.48;
#: before the similarity global path 0.81, 0.54, 0.51, 0.43; at 50 steps half the prompts had not
#: yet left the still sketch)
SHIFT_MARGIN = 0.10
#: the sketch also turned clockwise (one sketch and one way, to keep the suite's time; both ways
#: at the SDS level in ``test_the_score_at_a_still_sketch_points_the_prompted_way``), and by how
#: many degrees at least, first to last frame: the classifier's threshold (measured +45, and -40
#: counterclockwise; the prior before the fourth stage followed none of the paper's 20 sketches'
#: 40 rotations)
TURNED, TURN, TURN_DEG = "bird.svg", "clockwise", 15.0


@pytest.mark.parametrize("posed_at", POSED_AT)
@pytest.mark.parametrize("motion", list(vocabulary()))
def test_the_worlds_motions_are_classified_as_themselves(motion, posed_at, tmp_path):
    sketch = livesketch.load_svg(EXAMPLES / "fish.svg")
    frames = motion_points(sketch.points, motion, 8, np.random.default_rng(0), WorldConfig(posed_at=posed_at))
    svg = livesketch.Animation(sketch, frames).write_svg(tmp_path / "animation.svg")
    assert measure_svg(svg).motion == motion
    assert measure(frames, CANVAS).residual_pct < 1e-6  # rigid motions leave no residual


@pytest.mark.parametrize("motion", ["left", "up", "clockwise", "growing", "shrinking"])
def test_a_clip_posed_in_the_middle_passes_the_drawing_halfway(motion):
    """``posed_at="middle"``: the middle frame of 9 is the drawing and the first is not;
    ``first`` keeps frame 0 on it."""
    sketch = livesketch.load_svg(EXAMPLES / "fish.svg")
    middle = motion_points(sketch.points, motion, 9, np.random.default_rng(0), WorldConfig(posed_at="middle"))
    first = motion_points(sketch.points, motion, 9, np.random.default_rng(0))
    np.testing.assert_allclose(middle[4], sketch.points, atol=1e-9)
    np.testing.assert_allclose(first[0], sketch.points, atol=1e-9)
    assert np.abs(middle[0] - sketch.points).max() > 0.05 * CANVAS
    with pytest.raises(ValueError, match="posed_at"):
        motion_points(sketch.points, motion, 8, np.random.default_rng(0), WorldConfig(posed_at="last"))


def test_made_up_subjects_move_the_phrase_and_the_default_captions_are_unchanged():
    """``WorldConfig.made_up``: subjects of one to three words, made-up ones among them, put the
    motion phrase at many token positions; at 0 the captions are drawn as before (the earlier
    stages' stream)."""
    from transformers import CLIPTokenizer

    def captions(config, n=300):
        rng = np.random.default_rng(3)
        return [caption("right", rng, config) for _ in range(n)]

    assert captions(WorldConfig()) == captions(WorldConfig(made_up=0.0))
    tokenizer = CLIPTokenizer.from_pretrained(str(toy_folder() / "tokenizer"))

    def phrase_positions(texts):
        return {tokenizer.tokenize(t).index("moving</w>") for t in texts}

    made_up = captions(WorldConfig(made_up=1.0))
    assert all(t.rstrip(".").endswith("moving to the right") for t in made_up)
    assert max(phrase_positions(made_up)) >= 15 > max(phrase_positions(captions(WorldConfig())))
    words = {w for t in made_up for w in t.rstrip(".").split()}
    assert len(words - set(SUBJECTS) - set(" ".join(TEMPLATES + tuple(vocabulary().values())).split())) > 50


def test_the_first_frames_pose_is_measured_against_the_input():
    """A clip that moves right but starts from the drawing shrunk to 60 %, turned 20 degrees and
    shifted: no motion measure from frame 0 sees that, the start measures do."""
    sketch = livesketch.load_svg(EXAMPLES / "fish.svg")
    centre = sketch.points.mean(axis=0)
    a = np.radians(20.0)
    turn = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    start = centre + 0.6 * (sketch.points - centre) @ turn.T + [0.05 * CANVAS, 0.0]
    frames = motion_points(start, "right", 8, np.random.default_rng(0))
    got = measure(frames, CANVAS, sketch.points)
    assert got.motion == "right" and got.input_residual_pct < 1e-6  # a similarity: no distortion
    assert got.start_size_pct == pytest.approx(40.0, abs=1e-6)
    assert got.start_turn_deg == pytest.approx(20.0, abs=1e-6)
    assert got.start_shift_pct == pytest.approx(5.0, abs=1e-6)
    kept = measure(motion_points(sketch.points, "right", 8, np.random.default_rng(0)), CANVAS, sketch.points)
    assert max(kept.start_size_pct, kept.start_turn_deg, kept.start_shift_pct) < 1e-6


def test_classification_thresholds():
    side = 256.0
    assert classify(-0.1 * side, 0, 0, 1, side) == "left" and classify(0, -0.1 * side, 0, 1, side) == "up"
    assert classify(0.09 * side, 0, 0, 1, side) == "unclear"  # below the threshold, above a third of it
    assert classify(0.03 * side, 0, 4.9, 1.04, side) == "still"
    assert classify(0, 0, 15, 1, side) == "clockwise" and classify(0, 0, -15, 1, side) == "counterclockwise"
    assert classify(0, 0, 0, 1.16, side) == "growing" and classify(0, 0, 0, 0.84, side) == "shrinking"
    assert classify(0.2 * side, 0, 16, 1, side) == "right"  # the one furthest past its threshold wins


def test_the_unseen_sketches_load_and_are_not_in_the_training_world():
    """``livesketch/bench/unseen`` measures sketches the toy prior never trained on: none of them
    may be one of the world's subjects (its example share draws from ``livesketch/examples``)."""
    from livesketch.prior.toy.world import _examples

    unseen = sorted((EXAMPLES.parent / "bench" / "unseen").glob("*.svg"))
    assert len(unseen) >= 4
    trained = [example.points for example in _examples()]
    for path in unseen:
        points = livesketch.load_svg(path).points
        assert len(points) >= 8, path.name
        assert not any(t.shape == points.shape and np.allclose(t, points) for t in trained), path.name


@pytest.fixture(scope="module")
def prior():
    return load_prior(TOY, device="cpu", num_frames=recommended(TOY)["animate"]["frames"])


def test_the_toy_prior_loads_by_name_with_its_recommended_settings(prior):
    assert prior.name == TOY and prior.resolution == (32, 32)
    assert (prior.sds.t_min, prior.sds.t_max) == (recommended(TOY)["sds"]["t_min"], recommended(TOY)["sds"]["t_max"])
    config = AnimateConfig.for_prior(TOY)
    assert (config.frames, config.steps) == (
        recommended(TOY)["animate"]["frames"],
        recommended(TOY)["animate"]["steps"],
    )
    assert AnimateConfig.for_prior(TOY, frames=5).frames == 5  # what the user sets wins
    assert AnimateConfig.for_prior("damo-vilab/text-to-video-ms-1.7b").frames == 24  # no file: the paper's


@pytest.mark.timeout(900)  # eight 100-step animations: ~3 min idle on 2 cores, more on a loaded box
def test_the_prompt_drives_the_motion_end_to_end(prior):
    """Left goes left and right goes right, up goes up, still stays still, clockwise turns clockwise.

    The shipped toy prior carries translation, rotation, stillness and scale through score
    distillation (docs/toy-prior.md); this check uses the first three. At the
    recommended settings (100 steps), measured from the animation's control points: right's x
    shift above left's by a margin (not each against the threshold), up's y shift upwards by the
    margin, still classified still; and the drawing keeps its look: the similarity-fit residual
    from the input sketch to each frame is below 3 % of the side on average (measured 0.06 %;
    0.97 % before the clip was anchored at its mean pose; with the paper's affine global path and
    a local rate of 5e-3, 7.7 %: squashed, slanted or stretched in every frame, which the
    residual from frame 0 cannot see); and "staying still"
    keeps the drawing's size and place (its first frame within 10 % of the input's size and 5 % of
    the side of its place; measured 0.27 % and 1.9 %, 0.02 % and 0.39 %; with no anchor 94 % and
    68 % off the size, still classified still). Injected bugs it catches
    (``tools/mutate.py``, the ``follow-*`` mutations): swapped guidance halves, a flipped SDS sign,
    frames and channels mixed up before the UNet, the text embedding dropped. The bird's clockwise
    turn, first to last frame, is at least ``TURN_DEG`` degrees clockwise.
    """
    phrases = vocabulary()
    config = AnimateConfig.for_prior(TOY)
    got = {}
    for name in SKETCHES:
        sketch = livesketch.load_svg(EXAMPLES / name)
        for motion in [m for m in MOTIONS if m != "up" or name == UP] + ([TURN] if name == TURNED else []):
            animation = animate(sketch, f"A {Path(name).stem} {phrases[motion]}.", prior=prior, config=config)
            got[name, motion] = measure(np.asarray(animation.frames), float(sketch.canvas), sketch.points)
    look = float(np.mean([m.input_residual_pct for m in got.values()]))
    assert look < 3.0, {k: round(m.input_residual_pct, 2) for k, m in got.items()}
    for name in SKETCHES:
        shift = got[name, "right"].translation_pct[0] - got[name, "left"].translation_pct[0]
        assert shift > 100 * SHIFT_MARGIN, f"{name}: right {got[name, 'right']}, left {got[name, 'left']}"
        assert got[name, "still"].motion == "still", f"{name} under 'staying still': {got[name, 'still']}"
        kept = got[name, "still"]
        assert kept.start_size_pct < 10.0 and kept.start_shift_pct < 5.0, (
            f"{name} under 'staying still' left the drawing's size or place: {kept}"
        )
    assert got[UP, "up"].translation_pct[1] < -100 * SHIFT_MARGIN, f"{UP} under 'moving up': {got[UP, 'up']}"
    assert got[TURNED, TURN].rotation_deg > TURN_DEG, f"{TURNED} under 'rotating clockwise': {got[TURNED, TURN]}"


def test_the_vocabulary_benchmark_measures_ink_moves_and_spread():
    import torch

    from research.vocabulary import ink_motion, shows

    frames = torch.ones(2, 3, 32, 32)
    frames[0, 0, 10:12, 8:10], frames[0, 2, 10:12, 16:18] = 0.0, 0.0  # a dot moving 8 px right
    frames[1, 0, 15:17, 15:17] = 0.0  # a 2 px square growing to 6 px about the same centre
    frames[1, 2, 13:19, 13:19] = 0.0
    dx, dy, ratio = ink_motion(frames)
    assert abs(float(dx[0]) - 8 / 32) < 1e-6 and abs(float(dy[0])) < 1e-6 and abs(float(ratio[0]) - 1) < 1e-6
    # rms distance to the centre: sqrt(2 * 0.25) for the 2 px square, sqrt(2 * (0.25 + 2.25 + 6.25) / 3) for 6 px
    assert abs(float(dx[1])) < 1e-6 and abs(float(ratio[1]) - (35 / 3) ** 0.5) < 1e-5
    assert shows("right", float(dx[0]), float(dy[0]), float(ratio[0])) and not shows("left", float(dx[0]), 0.0, 1.0)
    assert shows("growing", 0.0, 0.0, float(ratio[1])) and shows("clockwise", 0.0, 0.0, 1.0) is None


def test_the_score_at_a_still_sketch_points_the_prompted_way():
    """The SDS descent direction at the still bird (``bench vocabulary``'s SDS probe): "left" shifts
    it left, "right" right, "up" up (y points down), "clockwise" turns it clockwise and
    "counterclockwise" the other way. The first-stage prior gave left and right the same value, the
    third both rotations the same sign; this is the prior-level twin of the end-to-end test,
    seconds instead of minutes."""
    from research.vocabulary import sds_directions

    got = sds_directions(TOY, draws=8, motions=("left", "right", "up", "clockwise", "counterclockwise"))
    assert got["left"][0] < 0 < got["right"][0], got
    assert got["up"][1] < 0, got
    assert got["counterclockwise"][3] < 0 < got["clockwise"][3], got


@pytest.mark.parametrize("subject", ["sapceship", "small red cat with a hat"])
def test_a_long_or_made_up_subject_does_not_turn_the_motion_around(subject):
    """The subject is free, whatever its length and tokens: "right" still pushes the still bird
    right and "left" left. "sapceship" (the paper's file name) is 7 tokens of the toy tokenizer,
    the hat cat 13; a subject word is one or two. Before the sixth stage the motion phrase had
    only been seen a few positions in, and both subjects turned the motion around (16 draws:
    "right" x -6,577 and -856, "left" -11,965 and +235); the paper's spaceship, whose file name
    is its subject, moved left for "right" and "up"."""
    from research.vocabulary import sds_directions

    got = sds_directions(TOY, draws=8, motions=("left", "right"), subject=subject)
    assert got["left"][0] < 0 < got["right"][0], got


def test_the_still_prompt_pulls_a_drifting_sketch_back():
    """``bench stillness`` at the bird: grown 10 % first to last frame, "staying still" shrinks it
    back (a negative log scale); moved 10 % of the side to the left, it moves it right. Measured
    with 24 draws: -1,033 (spread 635) and +18,935 (spread 12,150); with the fourth-stage prior
    the runner of the paper's 20, whose still prompt drifted, got -47 (spread 195) for the growth."""
    from research.stillness import stillness

    got = stillness(TOY, [EXAMPLES / "bird.svg"], draws=8)["bird.svg"]
    assert got["grown"]["mean"][2] < 0, got
    assert got["moved"]["mean"][0] > 0, got


def test_the_stillness_study_names_a_missing_sketch_and_exits_2(tmp_path, capsys):
    from research.stillness import main

    assert main(["--sketches", str(tmp_path)]) == 2
    assert "no .svg sketches" in capsys.readouterr().err
    assert main(["--sketches", str(EXAMPLES), "--only", "nothing.svg"]) == 2
    err = capsys.readouterr().err
    assert "no sketch 'nothing.svg'" in err and len(err.strip().splitlines()) == 1


def test_bench_follow_flags_reach_the_settings():
    from livesketch.bench.follow import overrides
    from livesketch.cli import build_parser

    args = build_parser().parse_args(["bench", "follow", "--anchor", "none", "--affine-global", "--lr-global", "0.005"])
    got = overrides(args)
    assert (
        got["anchor"] == "none" and got["lr_global"] == 0.005 and got["shear"] == 0.1 and got["uniform_scale"] is False
    )
    assert "anchor" not in overrides(build_parser().parse_args(["bench", "follow"]))  # the prior's recommended
