"""The neural displacement field: control points of the still sketch -> control points of every frame.

Design (why it differs from the authors' code, see ../shared/reference/official-implementation.md):

* Input: the sketch's N control points tiled over F frames, relative to the sketch's centre (the
  mean of its control points). The network sees them normalised by half the canvas; offsets come
  out in canvas pixels (scaled by ``canvas / 256`` so the learning rates mean the same on any
  working canvas).
* Embedding, per (frame, point) token: a shared ``Linear(2, d)`` projection of the point plus two
  fixed sinusoidal encodings, one of the frame index and one of the point index. Kept separate
  (not one encoding of the flat index ``frame * N + point``) so nothing depends on N x F. They
  fill distinct halves of the d channels (point code in the first, frame code in the second):
  added on the same channels, the same sinusoid of i and of j made token (frame i, point j) and
  token (frame j, point i) identical (``split_encoding=False`` keeps that, for the ablation). With
  ``loop`` the frame encoding is periodic in F (frame F is frame 0), so the network treats the
  seam between the last and first frame like any other step. Then a shared trunk
  ``LayerNorm -> LeakyReLU -> Linear(d, d)``; the shared part is stepped by both optimisers.
* Local path: a per-token MLP (weights shared over points and frames) whose input is the token's
  feature concatenated with its frame's mean feature (per-frame context), giving an unconstrained
  2-D offset. The reference flattens all tokens into one layer (26M parameters for 16 strokes,
  growing with strokes x frames); here the parameter count is independent of N and F.
* Global path: per frame, the mean of its tokens' features -> MLP -> four heads (scale has its own
  head, unlike the reference's bug): scale (2), shear (2), rotation (1), translation (2), each
  multiplied by its user weight (:class:`livesketch.defaults.GlobalWeights`). The frame's transform
  ``M = R(theta) Sh(shear) S(1 + scale)`` acts about the sketch's centre, plus the translation.
  With ``uniform_scale`` (one factor, the mean of the scale head's two) and a shear weight of 0,
  M is a similarity: the global path can move, turn and scale the drawing but not squash or slant
  it. The toy prior recommends that: with the full affine its score distorted the drawing the
  same way in every frame (docs/toy-prior.md).
* When both paths exist the local offsets are made mean-free per frame (``mean_free``): the sketch's centroid
  moves only by the global translation. Otherwise "local +d, global -d" is a null direction of the
  loss along which Adam (which normalises tiny gradients up) lets the two paths drift apart by tens
  of pixels while cancelling out; it also makes a translation weight of 0 mean "no translation".
  With the global path off (ablation) the local path moves freely.
* Anchor (``anchor``): SDS scores motion, but nothing in it ties the clip to the drawing as drawn:
  a transform shared by every frame changes no frame-to-frame motion, and Adam (which normalises
  a weak but steady gradient up to a full step) lets such a common part run: with the toy prior
  and no anchor, "staying still" stayed still and yet left the drawing far off its size in every
  frame (docs/toy-prior.md). ``first`` subtracts
  frame 0's raw head outputs and local offsets from every frame's (frame 0 is the drawing;
  motion starts there), ``mean`` subtracts their mean over frames (the clip's mean pose is the
  drawing's, as the mean-free local offsets keep each frame's centroid). ``none`` is the
  paper's field. The direct field (no network) has no anchor.
* Output: ``initial + local + global`` with ``global = M p - p + t`` for the centre-relative initial
  point ``p`` (the transform acts on the still sketch, as in the paper's formulation).
* Initialisation: the last layer of the local path and every global head are zero, so step 0 is
  exactly the still sketch (the reference starts with ~0.6 px local and up to ~9 px global offsets).
* No dropout: the reference's always-on dropout only adds noise to the optimised result.

Scenes (:class:`GroupedField`): a sketch of several objects gets one such field per moving group
(object), built on that group's points alone: its own global path (per-frame transform about the
group's own centre, with the four weights) and its own local path, mean-free and anchored within
the group. Nothing is shared between groups, so a group's parameters move only its own points and
one group's score cannot push another (cross-talk comes only from a scene-level score). A group
that is not animated has no field: its points stay as drawn in every frame.

Ablations (the paper's): ``local=False`` (global path only), ``global_=False`` (local only), and
:class:`DirectField`, the "no network" baseline that optimises every frame's offsets directly.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from livesketch.defaults import ANCHORS, GlobalWeights

#: feature width of every layer of the field
FIELD_WIDTH = 128
#: offsets are produced in pixels of a 256 canvas, then scaled to the working canvas
_REFERENCE_CANVAS = 256.0
#: learning-rate factor of the "no network" offsets: Adam moves each weight by about ``lr`` per
#: step, so a layer of fan-in d = 128 with activations of magnitude ~0.5 moves its output by about
#: 64 * lr pixels; free offsets get the same reach per step
DIRECT_LR_SCALE = 64.0


def point_encoding(num_points: int, width: int) -> torch.Tensor:
    """(N, width) transformer-style sinusoidal encoding of the point index."""
    pos = torch.arange(num_points, dtype=torch.float64)[:, None]
    freq = torch.exp(-math.log(10000.0) * torch.arange(0, width, 2, dtype=torch.float64) / width)
    angle = pos * freq[None, :]
    return torch.stack([angle.sin(), angle.cos()], dim=-1).reshape(num_points, width).float()


def frame_encoding(
    num_frames: int, width: int, *, periodic: bool = False, at: torch.Tensor | None = None
) -> torch.Tensor:
    """(F, width) sinusoidal encoding of the frame index.

    Non-periodic: the transformer encoding of the frame index. Periodic (for looping): harmonics
    ``sin/cos(2 pi k f / F)`` for k = 1 .. F // 2 (cycled to fill the width), so frame F encodes
    exactly as frame 0 and the seam is an ordinary step. ``at`` evaluates other (even fractional)
    frame positions, e.g. ``F`` to check the loop closure.
    """
    pos = torch.arange(num_frames, dtype=torch.float64) if at is None else at.to(torch.float64)
    half = width // 2
    if periodic:
        harmonics = 1 + torch.arange(half, dtype=torch.float64) % max(1, num_frames // 2)
        freq = 2.0 * math.pi * harmonics / num_frames
    else:
        freq = torch.exp(-math.log(10000.0) * torch.arange(0, width, 2, dtype=torch.float64) / width)
    angle = pos[:, None] * freq[None, :]
    return torch.stack([angle.sin(), angle.cos()], dim=-1).reshape(len(pos), width).float()


def token_encoding(
    num_frames: int, num_points: int, width: int, *, periodic: bool = False, split: bool = True
) -> torch.Tensor:
    """(F, N, width) fixed encoding of every (frame, point) token.

    ``split``: point code in channels [0, width/2), frame code in [width/2, width), so no two
    tokens share a code. Otherwise both codes are added over all channels (the symmetric variant).
    """
    if not split:
        return point_encoding(num_points, width)[None] + frame_encoding(num_frames, width, periodic=periodic)[:, None]
    half = width // 2
    points = point_encoding(num_points, half)[None].expand(num_frames, -1, -1)
    frames = frame_encoding(num_frames, width - half, periodic=periodic)[:, None].expand(-1, num_points, -1)
    return torch.cat([points, frames], dim=-1)


def _block(n_in: int, n_out: int) -> list[nn.Module]:
    return [nn.Linear(n_in, n_out), nn.LayerNorm(n_out), nn.LeakyReLU(0.2)]


def _zero(layer: nn.Linear) -> nn.Linear:
    nn.init.zeros_(layer.weight)
    nn.init.zeros_(layer.bias)
    return layer


class _FieldBase(nn.Module):
    """What the animator needs from a field: forward() -> (F, N, 2) points and three parameter groups."""

    def __init__(self, points: np.ndarray, centre: np.ndarray, canvas: int, num_frames: int) -> None:
        super().__init__()
        if num_frames < 1:
            raise ValueError("num_frames must be at least 1")
        self.num_frames = int(num_frames)
        self.canvas = int(canvas)
        self.register_buffer("base", torch.as_tensor(np.asarray(points), dtype=torch.float32), persistent=False)
        self.register_buffer("centre", torch.as_tensor(np.asarray(centre), dtype=torch.float32), persistent=False)

    @property
    def num_points(self) -> int:
        """N, the control points per frame."""
        return int(self.base.shape[0])

    def parameter_groups(self) -> dict[str, list[nn.Parameter]]:
        """``{"shared", "local", "global"}`` -> parameters (empty lists where a path is off)."""
        raise NotImplementedError

    def parts(self) -> dict[str, torch.Tensor]:
        """``local`` and ``global`` (F, N, 2) pixel offsets whose sum plus ``base`` is the output."""
        raise NotImplementedError

    def forward(self) -> torch.Tensor:
        """(F, N, 2) control points of every frame in canvas pixels."""
        parts = self.parts()
        return self.base[None] + parts["local"] + parts["global"]


class DisplacementField(_FieldBase):
    """The neural displacement field (see the module docstring for the design).

    Args:
        points: (N, 2) control points of the still sketch in canvas pixels.
        centre: (2,) the point the global transforms act about (the sketch's centre).
        canvas: side of the working canvas in pixels.
        num_frames: F.
        local, global_: which paths exist (the paper's ablations switch one off).
        weights: the global transform's per-part weights.
        loop: periodic frame encoding, so the last frame leads back into the first.
        mean_free: with both paths, remove each frame's mean local offset (translation is global).
        uniform_scale: one scale factor for x and y (the mean of the scale head's two outputs), so
            the global path is a similarity when the shear weight is 0.
        split_encoding: frame and point codes on distinct channels (see :func:`token_encoding`).
        width: feature width d (a multiple of 4).
    """

    def __init__(
        self,
        points: np.ndarray,
        centre: np.ndarray,
        canvas: int,
        num_frames: int,
        *,
        local: bool = True,
        global_: bool = True,
        weights: GlobalWeights = GlobalWeights(),
        loop: bool = False,
        mean_free: bool = True,
        uniform_scale: bool = False,
        anchor: str = "none",
        split_encoding: bool = True,
        width: int = FIELD_WIDTH,
    ) -> None:
        super().__init__(points, centre, canvas, num_frames)
        if not (local or global_):
            raise ValueError("a displacement field needs its local path, its global path or both")
        if width % 4:
            raise ValueError("width must be a multiple of 4")
        self.weights = weights
        self.loop = loop
        self.mean_free = mean_free
        self.uniform_scale = uniform_scale
        if anchor not in ANCHORS:
            raise ValueError(f"unknown anchor {anchor!r}; choose one of {', '.join(ANCHORS)}")
        self.anchor = anchor
        self.px = self.canvas / _REFERENCE_CANVAS
        n = self.num_points
        self.register_buffer("coords", (self.base - self.centre) / (self.canvas / 2.0), persistent=False)
        self.register_buffer(
            "encoding", token_encoding(num_frames, n, width, periodic=loop, split=split_encoding), persistent=False
        )
        self.project = nn.Linear(2, width)
        self.trunk = nn.Sequential(nn.LayerNorm(width), nn.LeakyReLU(0.2), nn.Linear(width, width))
        self.local_mlp = (
            nn.Sequential(*_block(2 * width, width), *_block(width, width), _zero(nn.Linear(width, 2)))
            if local
            else None
        )
        if global_:
            self.global_mlp = nn.Sequential(*_block(width, width), *_block(width, width))
            self.heads = nn.ModuleDict(
                {
                    name: _zero(nn.Linear(width, k))
                    for name, k in (("scale", 2), ("shear", 2), ("rotation", 1), ("translation", 2))
                }
            )
        else:
            self.global_mlp = None
            self.heads = None

    def parameter_groups(self) -> dict[str, list[nn.Parameter]]:
        """Shared (projection + trunk), local and global parameters; each group is stepped by its pass."""
        shared = [*self.project.parameters(), *self.trunk.parameters()]
        local = list(self.local_mlp.parameters()) if self.local_mlp is not None else []
        glob = [*self.global_mlp.parameters(), *self.heads.parameters()] if self.global_mlp is not None else []
        return {"shared": shared, "local": local, "global": glob}

    def features(self) -> torch.Tensor:
        """(F, N, d) token features after the shared trunk."""
        return self.trunk(self.project(self.coords)[None] + self.encoding)

    def transforms(self, features: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """Per-frame global transform parameters after weighting: scale (F, 2) as factors, shear
        (F, 2), rotation (F,) radians, translation (F, 2) canvas pixels, matrix (F, 2, 2)."""
        f = self.features() if features is None else features
        g = self.global_mlp(f.mean(dim=1))
        w = self.weights
        raw = {name: self._anchored(head(g)) for name, head in self.heads.items()}
        raw_scale = raw["scale"]
        if self.uniform_scale:
            raw_scale = raw_scale.mean(dim=-1, keepdim=True).expand(-1, 2)
        scale = 1.0 + w.scale * raw_scale
        shear = w.shear * raw["shear"]
        theta = w.rotation * raw["rotation"][:, 0]
        translation = w.translation * self.px * raw["translation"]
        cos, sin = theta.cos(), theta.sin()
        rot = torch.stack([torch.stack([cos, -sin], -1), torch.stack([sin, cos], -1)], -2)
        one = torch.ones_like(theta)
        sh = torch.stack([torch.stack([one, shear[:, 0]], -1), torch.stack([shear[:, 1], one], -1)], -2)
        matrix = rot @ sh @ torch.diag_embed(scale)
        return {"scale": scale, "shear": shear, "rotation": theta, "translation": translation, "matrix": matrix}

    def _anchored(self, per_frame: torch.Tensor) -> torch.Tensor:
        """``per_frame`` (F, ...) less frame 0's value (``first``) or the mean over frames (``mean``)."""
        if self.anchor == "first":
            return per_frame - per_frame[:1]
        if self.anchor == "mean":
            return per_frame - per_frame.mean(dim=0, keepdim=True)
        return per_frame

    def parts(self) -> dict[str, torch.Tensor]:
        """Local and global offsets (F, N, 2) in canvas pixels."""
        f = self.features()
        zeros = torch.zeros(self.num_frames, self.num_points, 2, device=self.base.device)
        if self.local_mlp is not None:
            context = f.mean(dim=1, keepdim=True).expand_as(f)
            local = self.px * self.local_mlp(torch.cat([f, context], dim=-1))
            if self.global_mlp is not None and self.mean_free:
                # Translation belongs to the global path: otherwise the two paths share a null
                # direction (local +d, global -d) along which Adam drifts without bound.
                local = local - local.mean(dim=1, keepdim=True)
            local = self._anchored(local)
        else:
            local = zeros
        if self.global_mlp is not None:
            t = self.transforms(f)
            p = self.base - self.centre
            glob = torch.einsum("fij,nj->fni", t["matrix"], p) - p[None] + t["translation"][:, None, :]
        else:
            glob = zeros
        return {"local": local, "global": glob}


class DirectField(_FieldBase):
    """The "no network" ablation: every frame's offsets (F, N, 2) are free parameters, zero at start.

    All of them form the ``local`` group; there is no shared or global part. The animator steps
    them at ``lr_local * DIRECT_LR_SCALE`` (the network's per-step reach in pixels).
    """

    def __init__(self, points: np.ndarray, centre: np.ndarray, canvas: int, num_frames: int) -> None:
        super().__init__(points, centre, canvas, num_frames)
        self.offsets = nn.Parameter(torch.zeros(self.num_frames, self.num_points, 2))

    def parameter_groups(self) -> dict[str, list[nn.Parameter]]:
        """Only the local group: the offsets."""
        return {"shared": [], "local": [self.offsets], "global": []}

    def parts(self) -> dict[str, torch.Tensor]:
        """The offsets are all local."""
        return {"local": self.offsets, "global": torch.zeros_like(self.offsets)}


class GroupedField(nn.Module):
    """Several fields side by side, each moving only its own points (see the module docstring).

    Args:
        points: (N, 2) all control points of the still sketch.
        num_frames: F.
        parts: (name, point indices, field) per moving group; each field is built on
            ``points[indices]`` (its own centre) and returns (F, len(indices), 2).

    ``forward`` gives (F, N, 2): every group's frames at its points, the points of no part
    repeated as drawn.
    """

    def __init__(self, points: np.ndarray, num_frames: int, parts: list[tuple[str, np.ndarray, nn.Module]]) -> None:
        super().__init__()
        n = len(points)
        self.num_frames = int(num_frames)
        self.names = [name for name, _, _ in parts]
        self.fields = nn.ModuleList([f for _, _, f in parts])
        moving = np.concatenate([np.asarray(idx, dtype=np.int64) for _, idx, _ in parts]) if parts else np.zeros(0)
        still = np.setdiff1d(np.arange(n), moving)
        order = np.concatenate([moving, still]).astype(np.int64)
        self.register_buffer("base", torch.as_tensor(np.asarray(points), dtype=torch.float32), persistent=False)
        self.register_buffer("still", torch.as_tensor(still, dtype=torch.long), persistent=False)
        self.register_buffer("inverse", torch.as_tensor(np.argsort(order), dtype=torch.long), persistent=False)

    @property
    def num_points(self) -> int:
        """N, the control points per frame."""
        return int(self.base.shape[0])

    def parameter_groups(self) -> dict[str, list[nn.Parameter]]:
        """Every part's shared, local and global parameters, joined group by group."""
        out: dict[str, list[nn.Parameter]] = {"shared": [], "local": [], "global": []}
        for f in self.fields:
            for key, params in f.parameter_groups().items():
                out[key] += params
        return out

    def _assemble(self, per_part: list[torch.Tensor], still: torch.Tensor) -> torch.Tensor:
        return torch.cat([*per_part, still], dim=1)[:, self.inverse]

    def parts(self) -> dict[str, torch.Tensor]:
        """Local and global offsets (F, N, 2); zero at the points of no part."""
        pieces = [f.parts() for f in self.fields]
        zeros = torch.zeros(self.num_frames, len(self.still), 2, device=self.base.device)
        return {key: self._assemble([p[key] for p in pieces], zeros) for key in ("local", "global")}

    def forward(self) -> torch.Tensor:
        """(F, N, 2) control points of every frame in canvas pixels."""
        still = self.base[self.still][None].expand(self.num_frames, -1, -1)
        return self._assemble([f() for f in self.fields], still)


def count_parameters(module: nn.Module) -> int:
    """Number of trainable scalars."""
    return sum(p.numel() for p in module.parameters() if p.requires_grad)
