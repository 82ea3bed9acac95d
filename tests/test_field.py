"""The displacement field: still sketch at step 0, parameters independent of the sketch's size,
global transforms as specified (own scale head, weights, about the centre), periodic frames."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from livesketch.field import (
    DirectField,
    DisplacementField,
    GlobalWeights,
    count_parameters,
    frame_encoding,
    point_encoding,
)
from livesketch.sketch import Sketch


def random_sketch(strokes: int, seed: int = 0) -> Sketch:
    """``strokes`` single-cubic open strokes scattered over the 256 canvas."""
    rng = np.random.default_rng(seed)
    starts = rng.uniform(30, 226, size=(strokes, 1, 2))
    return Sketch.from_strokes(list(starts + rng.normal(0, 12, size=(strokes, 4, 2))))


@pytest.mark.parametrize("kwargs", [{}, {"local": False}, {"global_": False}, {"loop": True}])
def test_initial_field_is_the_still_sketch(kwargs):
    sketch = random_sketch(16)
    field = DisplacementField(sketch.points, sketch.centre(), sketch.canvas, 6, **kwargs)
    out = field()
    assert out.shape == (6, sketch.num_points, 2)
    expected = torch.as_tensor(sketch.points, dtype=torch.float32).expand(6, -1, -1)
    assert torch.equal(out, expected)
    direct = DirectField(sketch.points, sketch.centre(), sketch.canvas, 6)
    assert torch.equal(direct(), expected)


def test_parameter_count_does_not_grow_with_strokes_or_frames():
    small, big = random_sketch(16), random_sketch(300, seed=1)
    n16 = count_parameters(DisplacementField(small.points, small.centre(), 256, 24))
    n300 = count_parameters(DisplacementField(big.points, big.centre(), 256, 24))
    n300_f8 = count_parameters(DisplacementField(big.points, big.centre(), 256, 8))
    assert n16 == n300 == n300_f8
    # The reference's flattened layers had 26M parameters for 16 strokes; this is ~0.1M.
    assert n16 < 200_000


def test_a_300_stroke_sketch_runs_forward_and_backward():
    big = random_sketch(300, seed=2)
    field = DisplacementField(big.points, big.centre(), 256, 24)
    out = field()
    assert out.shape == (24, 1200, 2)
    (out**2).mean().backward()
    grads = [p.grad for p in field.parameters() if p.grad is not None]
    assert grads and all(torch.isfinite(g).all() for g in grads)


def test_parameter_groups_partition_the_parameters():
    sketch = random_sketch(8)
    field = DisplacementField(sketch.points, sketch.centre(), 256, 4)
    groups = field.parameter_groups()
    ids = [id(p) for g in groups.values() for p in g]
    assert len(ids) == len(set(ids)) == len(list(field.parameters()))
    assert groups["shared"] and groups["local"] and groups["global"]
    assert DisplacementField(sketch.points, sketch.centre(), 256, 4, local=False).parameter_groups()["local"] == []
    assert DisplacementField(sketch.points, sketch.centre(), 256, 4, global_=False).parameter_groups()["global"] == []
    with pytest.raises(ValueError):
        DisplacementField(sketch.points, sketch.centre(), 256, 4, local=False, global_=False)


def _set_heads(field: DisplacementField, **biases: list[float]) -> None:
    with torch.no_grad():
        for name, values in biases.items():
            field.heads[name].bias.copy_(torch.tensor(values))


def test_global_transform_is_weighted_affine_about_the_centre():
    sketch = random_sketch(10, seed=3)
    w = GlobalWeights(translation=1.0, rotation=0.01, scale=0.05, shear=0.1)
    field = DisplacementField(sketch.points, sketch.centre(), 256, 3, local=False, weights=w)
    _set_heads(field, translation=[5.0, -3.0], rotation=[20.0], scale=[2.0, -4.0], shear=[1.0, -0.5])
    t = field.transforms()
    theta = 0.2  # 0.01 * 20 rad
    np.testing.assert_allclose(t["rotation"].detach().numpy(), theta, rtol=1e-6)
    np.testing.assert_allclose(t["scale"].detach().numpy(), [[1.1, 0.8]] * 3, rtol=1e-6)
    np.testing.assert_allclose(t["shear"].detach().numpy(), [[0.1, -0.05]] * 3, rtol=1e-6)
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    matrix = rot @ np.array([[1.0, 0.1], [-0.05, 1.0]]) @ np.diag([1.1, 0.8])
    c = sketch.centre()
    expected = (sketch.points - c) @ matrix.T + c + np.array([5.0, -3.0])
    np.testing.assert_allclose(field().detach().numpy()[1], expected, atol=1e-3)


def test_a_uniform_scale_and_no_shear_make_the_global_path_a_similarity():
    sketch = random_sketch(10, seed=5)
    field = DisplacementField(
        sketch.points,
        sketch.centre(),
        256,
        3,
        local=False,
        uniform_scale=True,
        weights=GlobalWeights(translation=1.0, rotation=0.01, scale=0.05, shear=0.0),
    )
    _set_heads(field, translation=[5.0, -3.0], rotation=[20.0], scale=[2.0, -4.0], shear=[1.0, -0.5])
    np.testing.assert_allclose(
        field.transforms()["scale"].detach().numpy(), [[0.95, 0.95]] * 3, rtol=1e-6
    )  # 1 + 0.05 * mean(2, -4)
    from livesketch.metrics import similarity_to_first

    fit = similarity_to_first(np.concatenate([sketch.points[None], field().detach().numpy()]))
    assert (
        float(fit.residual_px.max()) < 1e-3 and abs(float(fit.scale[1]) - 0.95) < 1e-5
    )  # moved, turned, scaled: not distorted


def _randomised(anchor: str) -> DisplacementField:
    sketch = random_sketch(8, seed=7)
    field = DisplacementField(sketch.points, sketch.centre(), 256, 5, anchor=anchor, uniform_scale=True)
    with torch.no_grad():
        field.local_mlp[-1].weight.normal_()
        for head in field.heads.values():
            head.weight.normal_()
            head.bias.normal_()
    return field


def test_anchor_first_keeps_frame_0_the_drawing_and_mean_keeps_the_mean_pose():
    free, first, mean = (_randomised(a) for a in ("none", "first", "mean"))
    base = torch.as_tensor(random_sketch(8, seed=7).points, dtype=torch.float32)
    assert (free()[0] - base).abs().max() > 1.0  # without an anchor every frame drifts, frame 0 too
    torch.testing.assert_close(first()[0], base)
    assert (first()[1:] - base).abs().max() > 1.0  # the other frames still move
    t, local = mean.transforms(), mean.parts()["local"]
    torch.testing.assert_close(t["translation"].mean(dim=0), torch.zeros(2), atol=1e-5, rtol=0)
    torch.testing.assert_close(t["rotation"].mean(), torch.tensor(0.0), atol=1e-6, rtol=0)
    torch.testing.assert_close(t["scale"].mean(dim=0), torch.ones(2))
    torch.testing.assert_close(local.mean(dim=0), torch.zeros_like(local[0]), atol=1e-5, rtol=0)
    assert t["translation"].std(dim=0).min() > 0.1
    with pytest.raises(ValueError, match="unknown anchor"):
        DisplacementField(base.numpy(), base.mean(0).numpy(), 256, 2, anchor="last")


def test_scale_has_its_own_head_and_zero_weight_disables_a_part():
    sketch = random_sketch(6, seed=4)
    field = DisplacementField(sketch.points, sketch.centre(), 256, 2, local=False)
    _set_heads(field, shear=[3.0, 3.0])
    assert torch.equal(field.transforms()["scale"], torch.ones(2, 2))  # the reference took scale from shear
    off = DisplacementField(sketch.points, sketch.centre(), 256, 2, local=False, weights=GlobalWeights(translation=0.0))
    _set_heads(off, translation=[40.0, 40.0])
    assert torch.equal(off(), torch.as_tensor(sketch.points, dtype=torch.float32).expand(2, -1, -1))


def test_no_dropout_forward_is_deterministic_in_train_mode():
    sketch = random_sketch(6, seed=5)
    field = DisplacementField(sketch.points, sketch.centre(), 256, 4)
    with torch.no_grad():
        field.local_mlp[-1].weight.normal_()
        field.heads["translation"].weight.normal_()
    field.train()
    assert torch.equal(field(), field())
    assert not any(isinstance(m, torch.nn.Dropout) for m in field.modules())


def test_offsets_differ_per_frame_and_point_once_trained():
    sketch = random_sketch(6, seed=6)
    field = DisplacementField(sketch.points, sketch.centre(), 256, 4)
    with torch.no_grad():
        field.local_mlp[-1].weight.normal_()
    local = field.parts()["local"].detach()
    assert local[0].std(dim=0).min() > 0  # points move differently
    assert (local[0] - local[1]).abs().max() > 1e-3  # frames differ


def test_periodic_frame_encoding_closes_the_loop():
    f = 8
    enc = frame_encoding(f, 64, periodic=True, at=torch.arange(f + 1, dtype=torch.float64))
    assert torch.allclose(enc[f], enc[0], atol=1e-6)
    seam = (enc[f - 1] - enc[0]).norm()
    step = (enc[1] - enc[0]).norm()
    assert torch.isclose(seam, step, rtol=1e-5)
    plain = frame_encoding(f, 64, at=torch.arange(f + 1, dtype=torch.float64))
    assert (plain[f] - plain[0]).norm() > 1.0
    assert point_encoding(5, 16).shape == (5, 16)
