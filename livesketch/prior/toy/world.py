"""The toy prior's world: procedural line drawings on white moving in one of fifteen known ways.

A *subject* is a random line drawing on the 256 px canvas: a few simple shapes (ellipses, boxes,
stars, polygons: closed cubic strokes) and free cubic strokes, in varied widths and dark colours,
or one of the project's example sketches, at a random size and place. A clip of one of the nine
*rigid* motions (:data:`RIGID`) moves the whole subject over ``frames`` frames, linearly in time:

* translation by 25-35 % of the canvas side to the left / right / up / down;
* rotation by 45-60 degrees about the subject's centre, clockwise or counterclockwise on screen
  (y points down, so a positive angle turns x towards y: clockwise);
* scaling about the centre to x1.4-1.6 (growing) or x0.6-0.7 (shrinking);
* staying still.

The six others go and come back over one cycle ``w(f) = sin(2 pi f / frames)`` (a loop: the
frame after the last would be the first; the drawn pose at frame 0 and, for an even count, halfway,
and for all but the wobble and the pulse, the mean pose), always the same way round (up, clockwise,
larger, to the right first), so the prompt names one motion and not two mirror images of it.
With ``u`` in [-1, 1] across the drawing's box (left to right), ``v`` in [0, 1] up it (0 at the
lowest point), ``C`` the canvas side:

* periodic, a similarity in every frame: bouncing, the centre moved by ``-(b / 2) C w`` in y
  (a bounce of height ``b`` = 10-14 % of the side); wobbling, turned by ``(a / 2) w`` about the
  centre (``a`` = 30-40 degrees from one side to the other); pulsing, scaled by ``r ** (w / 2)``
  (largest over smallest ``r`` = 1.3-1.4);
* non-rigid: swaying, every point moved sideways by ``(s / 2) C w v^2`` (the base still, the top
  swinging by ``s`` = 10-20 % of the side); flapping, moved up by ``(h / 2) C w |u|`` (both sides
  together, the tips by ``h`` = 10-16 %); waving, moved down by ``A C sin(2 pi u - 2 pi f /
  frames)``, a wave of amplitude ``A`` = 4-8 % travelling one wavelength to the right over the clip.

Every magnitude is well above the thresholds :mod:`livesketch.metrics.motion_classes` names the
motions with (10 % of the side, 15 degrees, 15 % of scale; a bounce's range 8 %, a wobble's 15
degrees, a pulse's 15 %; a sway's or flap's range 3 %, a wave's amplitude 2 %), so the motions are
unambiguous. A world draws only the motions its config lists (``WorldConfig.motions``, by default
the nine rigid ones, so the stages trained before the other six keep their clips). Frames are drawn by the
project's own rasterizer at the size ``animate`` renders and brought to the prior's resolution by
the same ``fit_frames`` the prior applies, so the prior is trained on exactly what it will score.
Captions name a random subject word (so the model learns to ignore it) and the motion phrase;
with ``WorldConfig.made_up`` some name a subject of one to three words, made-up ones among them,
so the phrase is read wherever it stands and whatever the subject's tokens are.
"""

from __future__ import annotations

import math
import string
from dataclasses import dataclass, replace
from importlib import resources

import numpy as np
import torch

from livesketch.metrics.motion_classes import PHRASES
from livesketch.sketch import Sketch

CANVAS = 256

#: motion name -> the phrase prompts use for it (every motion the world can draw: the named motions
#: of motion-classes.md, in the words the metrics name them with)
MOTIONS = {name: phrase for name, phrase in PHRASES.items() if name != "unclear"}
#: the nine motions that move the whole drawing one way (the shipped prior's first six stages)
RIGID = ("left", "right", "up", "down", "clockwise", "counterclockwise", "growing", "shrinking", "still")

SUBJECTS = (
    "cat dog horse bird fish butterfly dolphin giraffe ballerina surfer man woman person boy girl "
    "flower tree leaf candle flame boat car bus train plane rocket spaceship kite ball star moon sun "
    "cloud house chair lamp cup bottle key clock bell hat shoe umbrella guitar saxophone drum robot "
    "dragon snake lizard frog turtle rabbit mouse squirrel kangaroo gazelle deer bear lion tiger "
    "elephant monkey owl eagle hummingbird duck swan penguin shark whale octopus crab snail bee "
    "ant spider ladybug dancer runner skater flag heart circle square triangle shape sketch drawing "
    "figure thing object toy balloon feather apple banana cherry mushroom cactus rose tulip"
).split()

TEMPLATES = ("A {subject} {phrase}.", "The {subject} is {phrase}.", "A {subject} is {phrase}.", "{subject} {phrase}")


#: where a clip's subject has its drawn pose (``WorldConfig.posed_at``)
POSED_AT = ("first", "middle")


@dataclass(frozen=True)
class WorldConfig:
    """Ranges of the procedural world.

    Attributes:
        frames: frames per clip.
        size: render size (px) before fitting to ``resolution`` (what ``animate`` renders at).
        resolution: side of the frames the prior sees.
        extent: range of the subject's larger side as a fraction of the canvas.
        translate, rotate_deg, grow, shrink: rigid motion magnitude ranges over the whole clip.
        bounce, wobble_deg, pulse, sway, flap, wave: ranges of the bounce's height, the wobble's
            angle from one side to the other, the pulse's largest over smallest scale, the sway's
            top and the flap's tips from one side to the other and the wave's amplitude (lengths
            as fractions of the canvas side; module docstring).
        example_share: share of subjects taken from the project's example sketches.
        posed_at: the frame at which a clip's subject has the drawn place and size: ``first`` (the
            clip starts there) or ``middle`` (it passes there halfway). With ``first`` the place
            and size of a middle frame tell the motion: a subject right of the centre is more
            often halfway through "moving right" than "left", a small one through "shrinking".
            Classifier-free guidance subtracts the unconditional score, so "staying still" then
            pushes such a subject toward the centre and makes a small one grow (``bench
            stillness``). With ``middle`` the middle frame is placed alike for every motion.
        made_up: share of captions whose subject is one to three words, each a subject word or
            made up (2-10 random letters). A subject word is one or two tokens, so the motion
            phrase always stood at the same few positions, and a prompt with a longer subject
            was read wrongly: "A sapceship moving to the right." (the paper's file name; 7
            tokens) and "A cat cat cat cat cat cat moving to the right." moved a sketch left.
            ``0`` draws no extra random number, so earlier stages' captions stay as they were.
        motions: the motions the world draws (keys of :data:`MOTIONS`), equally often and in this
            order of labels. The default, the nine rigid ones, is what the first six stages drew.
    """

    frames: int = 8
    size: int = 64
    resolution: int = 32
    extent: tuple[float, float] = (0.35, 0.85)
    translate: tuple[float, float] = (0.25, 0.35)
    rotate_deg: tuple[float, float] = (45.0, 60.0)
    grow: tuple[float, float] = (1.4, 1.6)
    shrink: tuple[float, float] = (0.6, 0.7)
    example_share: float = 0.1
    posed_at: str = "first"
    made_up: float = 0.0
    bounce: tuple[float, float] = (0.10, 0.14)
    wobble_deg: tuple[float, float] = (30.0, 40.0)
    pulse: tuple[float, float] = (1.3, 1.4)
    sway: tuple[float, float] = (0.10, 0.20)
    flap: tuple[float, float] = (0.10, 0.16)
    wave: tuple[float, float] = (0.04, 0.08)
    motions: tuple[str, ...] = RIGID

    def __post_init__(self):
        if self.posed_at not in POSED_AT:
            raise ValueError(f"unknown posed_at {self.posed_at!r}; choose one of {', '.join(POSED_AT)}")
        unknown = [m for m in self.motions if m not in MOTIONS]
        if unknown:
            raise ValueError(f"unknown motion {unknown[0]!r} in motions; choose from {', '.join(MOTIONS)}")
        if not self.motions or len(set(self.motions)) != len(self.motions):
            raise ValueError(f"motions must name at least one motion, each once; got {list(self.motions)}")


def caption(motion: str, rng: np.random.Generator, config: WorldConfig = WorldConfig()) -> str:
    """A prompt for ``motion`` with a random template and subject (``config.made_up``)."""
    template = TEMPLATES[rng.integers(len(TEMPLATES))]
    if config.made_up and rng.uniform() < config.made_up:
        subject = " ".join(
            _made_up_word(rng) if rng.uniform() < 0.5 else _subject_word(rng) for _ in range(rng.integers(1, 4))
        )
    else:
        subject = _subject_word(rng)
    return template.format(subject=subject, phrase=MOTIONS[motion])


def _subject_word(rng: np.random.Generator) -> str:
    return SUBJECTS[rng.integers(len(SUBJECTS))]


def _made_up_word(rng: np.random.Generator) -> str:
    return "".join(rng.choice(list(string.ascii_lowercase), int(rng.integers(2, 11))))


def _line(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A straight cubic from a towards b (without b): a, a + (b-a)/3, a + 2(b-a)/3."""
    return np.stack([a, a + (b - a) / 3.0, a + 2.0 * (b - a) / 3.0])


def _polygon(vertices: np.ndarray) -> np.ndarray:
    """A closed stroke of straight cubics through ``vertices`` (3 points per side)."""
    return np.concatenate([_line(vertices[i], vertices[(i + 1) % len(vertices)]) for i in range(len(vertices))])


def _ellipse(rx: float, ry: float, angle: float) -> np.ndarray:
    """A closed 4-cubic ellipse around the origin (kappa = 0.5523 tangent handles)."""
    k = 0.5523
    unit = np.array(
        [[1, 0], [1, k], [k, 1], [0, 1], [-k, 1], [-1, k], [-1, 0], [-1, -k], [-k, -1], [0, -1], [k, -1], [1, -k]],
        dtype=float,
    )
    pts = unit * [rx, ry]
    c, s = math.cos(angle), math.sin(angle)
    return pts @ np.array([[c, s], [-s, c]])


def _shape(rng: np.random.Generator) -> tuple[np.ndarray, bool]:
    """One simple shape around the origin with unit-ish radius: (control points, closed)."""
    kind = rng.integers(5)
    angle = rng.uniform(0, 2 * math.pi)
    if kind == 0:
        return _ellipse(rng.uniform(0.4, 1.0), rng.uniform(0.2, 1.0), angle), True
    if kind == 1:  # box
        w, h = rng.uniform(0.3, 1.0, 2)
        corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
    elif kind == 2:  # star
        n = int(rng.integers(4, 7))
        radii = np.where(np.arange(2 * n) % 2 == 0, 1.0, rng.uniform(0.35, 0.6))
        a = np.arange(2 * n) * math.pi / n
        corners = np.stack([np.cos(a), np.sin(a)], 1) * radii[:, None]
    elif kind == 3:  # irregular polygon
        n = int(rng.integers(3, 7))
        a = np.sort(rng.uniform(0, 2 * math.pi, n))
        corners = np.stack([np.cos(a), np.sin(a)], 1) * rng.uniform(0.5, 1.0, (n, 1))
    else:  # open zig-zag / polyline of straight segments
        n = int(rng.integers(2, 5))
        vertices = rng.uniform(-1, 1, (n + 1, 2))
        pts = np.concatenate([_line(vertices[i], vertices[i + 1]) for i in range(n)] + [vertices[-1:]])
        return pts, False
    c, s = math.cos(angle), math.sin(angle)
    return _polygon(corners @ np.array([[c, s], [-s, c]])), True


def _curve(rng: np.random.Generator) -> np.ndarray:
    """A free open stroke of 1-3 cubic segments in the unit square around the origin."""
    n = int(rng.integers(1, 4))
    start = rng.uniform(-1, 1, 2)
    pts = [start]
    for _ in range(n):
        pts.extend(pts[-1] + rng.normal(0, 0.45, (3, 2)))
    return np.clip(np.array(pts), -1.2, 1.2)


def _examples() -> list[Sketch]:
    import livesketch

    folder = resources.files("livesketch").joinpath("examples")
    return [
        livesketch.load_svg(str(p)) for p in sorted(folder.iterdir(), key=lambda p: p.name) if p.name.endswith(".svg")
    ]


class SubjectMaker:
    """Draws random subjects (Sketch objects on the 256 canvas)."""

    def __init__(self, config: WorldConfig = WorldConfig()) -> None:
        self.config = config
        self.examples = _examples() if config.example_share > 0 else []

    def _procedural(self, rng: np.random.Generator) -> Sketch:
        strokes, closed = [], []
        for _ in range(int(rng.integers(0, 4))):
            pts, is_closed = _shape(rng)
            pts = pts * rng.uniform(0.25, 0.6) + rng.uniform(-0.6, 0.6, 2)
            strokes.append(pts)
            closed.append(is_closed)
        for _ in range(int(rng.integers(2 if strokes else 4, 14))):
            strokes.append(_curve(rng) * rng.uniform(0.3, 0.8) + rng.uniform(-0.4, 0.4, 2))
            closed.append(False)
        return Sketch.from_strokes(strokes, closed=closed, canvas=CANVAS)

    def __call__(self, rng: np.random.Generator) -> Sketch:
        """A subject at a random size and place, with random stroke widths and colours."""
        cfg = self.config
        if self.examples and rng.uniform() < cfg.example_share:
            sketch = self.examples[rng.integers(len(self.examples))]
        else:
            sketch = self._procedural(rng)
        pts = sketch.points - sketch.points.mean(axis=0)
        side = float(np.max(pts.max(axis=0) - pts.min(axis=0))) or 1.0
        scale = rng.uniform(*cfg.extent) * CANVAS / side
        if rng.uniform() < 0.5:
            pts = pts * [-1.0, 1.0]  # mirror: no motion may be told from the subject's pose
        centre = CANVAS * rng.uniform(0.3, 0.7, 2)
        s = sketch.num_strokes
        dark = rng.uniform() < 0.7
        colors = np.zeros((s, 3)) if dark else np.tile(rng.uniform(0.0, 0.6, 3), (s, 1))
        return replace(
            sketch,
            points=pts * scale + centre,
            widths=np.full(s, rng.uniform(1.5, 5.0)),
            colors=colors,
            opacities=np.ones(s),
            fill_opacities=np.zeros(s),
            canvas=CANVAS,
            warnings=[],
        )


def motion_points(
    points: np.ndarray, motion: str, frames: int, rng: np.random.Generator, config: WorldConfig = WorldConfig()
) -> np.ndarray:
    """(frames, N, 2) control points of ``points`` (N, 2) moving by ``motion`` linearly in time,
    ``points`` at the first frame or halfway (``config.posed_at``)."""
    u = np.linspace(0.0, 1.0, frames)[:, None, None] - (0.5 if config.posed_at == "middle" else 0.0)
    centre = points.mean(axis=0)
    p = points - centre
    if motion in ("left", "right", "up", "down"):
        d = rng.uniform(*config.translate) * CANVAS
        step = {"left": (-d, 0.0), "right": (d, 0.0), "up": (0.0, -d), "down": (0.0, d)}[motion]
        return points[None] + u * np.array(step)
    if motion in ("clockwise", "counterclockwise"):
        a = math.radians(rng.uniform(*config.rotate_deg)) * (1.0 if motion == "clockwise" else -1.0) * u[:, 0, 0]
        c, s = np.cos(a)[:, None], np.sin(a)[:, None]
        rotated = np.stack([c * p[None, :, 0] - s * p[None, :, 1], s * p[None, :, 0] + c * p[None, :, 1]], axis=-1)
        return centre + rotated
    if motion in ("growing", "shrinking"):
        r = rng.uniform(*(config.grow if motion == "growing" else config.shrink))
        return centre + p[None] * r**u
    if motion == "still":
        return np.repeat(points[None], frames, axis=0)
    if motion in MOTIONS:
        return _cycle(points, motion, frames, rng, config)
    raise ValueError(f"unknown motion {motion!r}; choose one of {', '.join(MOTIONS)}")


def _box(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``u`` in [-1, 1] across the box of (N, 2) ``points``, ``v`` in [0, 1] up it (0 at the lowest)."""
    low, high = points.min(axis=0), points.max(axis=0)
    width, height = np.where(high - low > 0, high - low, 1.0)
    return 2.0 * (points[:, 0] - low[0]) / width - 1.0, (high[1] - points[:, 1]) / height


def _cycle(points: np.ndarray, motion: str, frames: int, rng: np.random.Generator, config: WorldConfig) -> np.ndarray:
    """(frames, N, 2) control points of a motion that goes and comes back (module docstring)."""
    f = np.arange(frames)[:, None]
    w = np.sin(2.0 * math.pi * f / frames)
    centre = points.mean(axis=0)
    p = points - centre
    u, v = _box(points)
    zero = np.zeros_like(w * u)
    if motion == "bouncing":
        return points[None] + np.stack([zero, zero - rng.uniform(*config.bounce) / 2.0 * CANVAS * w], axis=-1)
    if motion == "wobbling":
        a = math.radians(rng.uniform(*config.wobble_deg)) / 2.0 * w
        c, s = np.cos(a), np.sin(a)
        return centre + np.stack([c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1]], axis=-1)
    if motion == "pulsing":
        return centre + p[None] * (rng.uniform(*config.pulse) ** (w / 2.0))[:, :, None]
    if motion == "swaying":
        return points[None] + np.stack([rng.uniform(*config.sway) / 2.0 * CANVAS * w * v * v, zero], axis=-1)
    if motion == "flapping":
        return points[None] + np.stack([zero, zero - rng.uniform(*config.flap) / 2.0 * CANVAS * w * np.abs(u)], axis=-1)
    wave = rng.uniform(*config.wave) * CANVAS * np.sin(2.0 * math.pi * u - 2.0 * math.pi * f / frames)
    return points[None] + np.stack([zero, wave], axis=-1)


def render_clips(
    count: int, seed: int, config: WorldConfig = WorldConfig(), augment_share: float = 0.5, progress: bool = False
) -> tuple[torch.Tensor, np.ndarray]:
    """``count`` clips as uint8 (count, frames, 3, res, res) and their motion indices (count,).

    Motions cycle through ``config.motions`` (the labels index it) so every one is equally frequent.
    ``augment_share`` of the clips get the SDS augmentation (one random perspective + crop for the
    whole clip), so the prior also knows warped renderings.
    """
    from livesketch.optim.augment import augment
    from livesketch.prior.frames import fit_frames
    from livesketch.raster import Rasterizer

    rng = np.random.default_rng(seed)
    gen = torch.Generator().manual_seed(seed)
    maker = SubjectMaker(config)
    names = list(config.motions)
    res = config.resolution
    clips = torch.empty((count, config.frames, 3, res, res), dtype=torch.uint8)
    labels = np.arange(count) % len(names)
    rng.shuffle(labels)
    from tqdm import tqdm

    with torch.no_grad():
        for i in tqdm(range(count), desc="toy world", unit="clip", disable=not progress, dynamic_ncols=True):
            subject = maker(rng)
            pts = motion_points(subject.points, names[labels[i]], config.frames, rng, config)
            frames = Rasterizer(subject, size=config.size)(torch.as_tensor(pts, dtype=torch.float32))
            if rng.uniform() < augment_share:
                frames = augment(frames, gen)
            clips[i] = (fit_frames(frames, (res, res)).clamp(0, 1) * 255).round().to(torch.uint8)
    return clips, labels
