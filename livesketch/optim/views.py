"""What the prior sees of a scene: one view per animated group, and optionally the whole scene.

A video prior learnt its motions from clips of one subject, framed: "a cat moving to the left" is a
cat of a good part of the frame crossing it. A scene of two objects at half size, scored as one
picture with one prompt, asks the prior for a clip it has not seen, and with a prompt per object
there is no single picture to give each prompt. So, as MoSketch's compositional SDS and
GroupSketch's per-group refinement do (../shared/reference/peers.md), every animated group is
scored on its own: its frames rendered *alone* (only its strokes), *cropped* to a fixed square
about its still box so the object is ``FRAME_SHARE`` of the view's side (the view does not follow
the object, so its motion shows as motion), widths zoomed alike, against its own prompt. The
optional *scene* view renders every stroke on the full canvas against the scene prompt, weighted
by ``scene_weight``, for what the groups do together.

The alternatives are kept for measuring (``livesketch bench follow --scenes``, docs/groups.md):
``context`` renders the whole scene in the group's crop with the other groups' points held fixed
(no gradient reaches them through this view), and ``crop=False`` scores each group on the full
canvas. The defaults are alone, cropped and no scene view: on the full canvas an object at half
size is scored as a small subject and can be read as another motion; the scene view's prompt
pulls every group at once, so it moves groups told to stay still a little; and alone makes a
group's result independent of what the other groups are told, at the cost of its own strokes
only. All views of a step go to the prior in one batch (:func:`livesketch.prior.base.batched_sds_loss`):
one denoiser call for every group, so another group adds a render, an encode and a larger batch,
not another call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from livesketch.raster import Rasterizer
from livesketch.sketch import Sketch

#: the object's longer side as a share of its view's side
FRAME_SHARE = 0.6
#: what a group's view shows: its strokes only, or the scene around it too
VIEW_KINDS = ("alone", "context")
#: the name of the scene view
SCENE = "scene"


@dataclass
class View:
    """One clip the prior scores: a group (or the scene) drawn through a fixed square window.

    ``points`` picks the sketch's points this view draws (None: all); canvas point ``p`` is drawn
    at ``(p - origin) * zoom``; ``moving`` (context views) marks the points that keep gradients.
    """

    name: str
    prompt: str
    weight: float
    rasterizer: Rasterizer
    points: torch.Tensor | None
    origin: np.ndarray
    zoom: float
    widths: np.ndarray
    moving: torch.Tensor | None = None


def window(sketch: Sketch, strokes: np.ndarray) -> tuple[np.ndarray, float]:
    """(origin, zoom) of the square about ``strokes``' still box (half the widest stroke added)
    in which they fill ``FRAME_SHARE`` of the side."""
    pts = sketch.points[sketch.point_index(strokes)]
    pad = float(np.max(sketch.widths[strokes])) / 2.0
    lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
    side = max(float((hi - lo).max()) / FRAME_SHARE, 1.0)
    centre = (lo + hi) / 2.0
    return centre - side / 2.0, sketch.canvas / side


class SceneViews:
    """Renders every view of a grouped run: points (F, N, 2) -> clips (V, F, 3, size, size).

    Args:
        sketch: the grouped sketch.
        scored: (name, stroke indices, prompt) of every animated group.
        scene_prompt: the scene's prompt (None: no scene view).
        size: the render size the prior sees.
        view: ``alone`` or ``context`` (see the module docstring).
        crop: frame each group in its own window (else the full canvas).
        scene_weight: the scene view's weight (0: no scene view).
    """

    def __init__(
        self,
        sketch: Sketch,
        scored: list[tuple[str, np.ndarray, str]],
        scene_prompt: str | None,
        *,
        size: int,
        view: str = "alone",
        crop: bool = True,
        scene_weight: float = 0.0,
    ) -> None:
        if view not in VIEW_KINDS:
            raise ValueError(f"view must be one of {VIEW_KINDS}")
        self.views: list[View] = []
        full = None
        for name, strokes, prompt in scored:
            origin, zoom = window(sketch, strokes) if crop else (np.zeros(2), 1.0)
            idx = sketch.point_index(strokes)
            if view == "alone":
                raster = Rasterizer(sketch.subsketch(strokes), size=size)
                self.views.append(
                    View(name, prompt, 1.0, raster, torch.as_tensor(idx), origin, zoom, sketch.widths[strokes] * zoom)
                )
            else:
                full = full or Rasterizer(sketch, size=size)
                mask = torch.zeros(sketch.num_points, dtype=torch.bool)
                mask[torch.as_tensor(idx)] = True
                self.views.append(View(name, prompt, 1.0, full, None, origin, zoom, sketch.widths * zoom, mask))
        if scene_prompt is not None and scene_weight > 0:
            full = full or Rasterizer(sketch, size=size)
            self.views.append(
                View(SCENE, scene_prompt, float(scene_weight), full, None, np.zeros(2), 1.0, sketch.widths)
            )

    @property
    def prompts(self) -> list[str]:
        """Each view's prompt, in order."""
        return [v.prompt for v in self.views]

    @property
    def weights(self) -> list[float]:
        """Each view's weight in the summed score, in order."""
        return [v.weight for v in self.views]

    def __call__(self, points: torch.Tensor) -> torch.Tensor:
        """(V, F, 3, size, size): every view's frames of ``points`` (F, N, 2)."""
        clips = []
        for v in self.views:
            pts = points
            if v.moving is not None:
                keep = v.moving.to(points.device)[None, :, None]
                pts = torch.where(keep, points, points.detach())
            if v.points is not None:
                pts = pts[:, v.points.to(points.device)]
            origin = torch.as_tensor(v.origin, dtype=pts.dtype, device=pts.device)
            clips.append(v.rasterizer((pts - origin) * v.zoom, v.widths))
        return torch.stack(clips)
