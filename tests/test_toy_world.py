"""The toy world's fifteen motions and the motion classes agree, and the nine rigid ones are drawn as before.

Every motion's world clip, on procedural subjects and the example sketches over several seeds, is
written to an animated SVG, read back as ``bench follow`` reads it, and named by
:func:`livesketch.metrics.motion_classes.classify` as the motion it was drawn as.
"""

from __future__ import annotations

import numpy as np
import pytest

import livesketch
from livesketch.metrics.motion_classes import classify, residual_after
from livesketch.prior.toy.world import CANVAS, MOTIONS, RIGID, SubjectMaker, WorldConfig, motion_points, render_clips

SEEDS = range(6)


@pytest.mark.parametrize("motion", list(MOTIONS))
def test_every_world_motion_is_named_as_itself(motion, tmp_path):
    config = WorldConfig(example_share=0.5, posed_at="middle")
    maker = SubjectMaker(config)
    for seed in SEEDS:
        rng = np.random.default_rng(seed)
        subject = maker(rng)
        frames = motion_points(subject.points, motion, config.frames, rng, config)
        svg = livesketch.Animation(subject, frames).write_svg(tmp_path / f"{seed}.svg")
        read = np.asarray(livesketch.load_animation(svg).frames)
        assert classify(read, CANVAS) == motion, (seed, subject.num_strokes)
        assert residual_after(frames, CANVAS, motion) < 1e-6  # drawn by its own generators alone


def test_the_world_draws_the_motions_its_config_lists():
    """The default world draws the nine rigid motions (the first six stages' clips); a config that
    lists others draws those, each equally often; an unknown or repeated name is refused."""
    config = WorldConfig(frames=4, size=32, resolution=16, example_share=0.0)
    _, labels = render_clips(18, 0, config)
    assert sorted(np.bincount(labels, minlength=len(RIGID))) == [2] * len(RIGID)
    listed = WorldConfig(frames=4, size=32, resolution=16, example_share=0.0, motions=("waving", "still"))
    clips, labels = render_clips(6, 0, listed)
    assert sorted(labels.tolist()) == [0, 0, 0, 1, 1, 1] and clips.shape == (6, 4, 3, 16, 16)
    with pytest.raises(ValueError, match="unknown motion 'dancing'"):
        WorldConfig(motions=("left", "dancing"))
    with pytest.raises(ValueError, match="each once"):
        WorldConfig(motions=("left", "left"))


def test_the_world_draws_the_named_motions_with_the_issues_phrases():
    """The world's vocabulary is the metrics' names, each with the exact phrase a prompt asks for it
    with (issue 26's list; eval and the page say the same words)."""
    from livesketch.metrics.motion_classes import NAMES

    assert set(NAMES) == set(MOTIONS) | {"unclear"}
    assert sorted(MOTIONS.values()) == sorted(
        [
            "moving to the left", "moving to the right", "moving up", "moving down", "rotating clockwise",
            "rotating counterclockwise", "growing", "shrinking", "staying still", "bouncing up and down",
            "wobbling", "pulsing", "swaying from side to side", "waving", "flapping",
        ]
    )  # fmt: skip
