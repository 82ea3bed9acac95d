"""The research scaffolding (research/, not shipped) still drives the package it studies."""

from __future__ import annotations

import numpy as np
import torch

from livesketch.field import DisplacementField
from research.ablation import field_variant


def _field(**kwargs) -> DisplacementField:
    points = torch.tensor(np.random.default_rng(0).uniform(0, 256, (12, 2)), dtype=torch.float32)
    return DisplacementField(points, points.mean(0), 256, 4, **kwargs)


def test_a_field_variant_reaches_every_field_built_inside_it_and_ends_with_the_block():
    with field_variant(mean_free=False, split_encoding=False):
        inside = _field()
        assert _field(mean_free=True).mean_free is False  # the study's setting wins
    after = _field()
    assert inside.mean_free is False and after.mean_free is True
    assert not torch.equal(inside.encoding, after.encoding)  # the symmetric encoding differs
