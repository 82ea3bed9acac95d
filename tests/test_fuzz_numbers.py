"""Numeric fuzz of load -> render -> export -> reimport: tiny, denormal, huge, NaN and malformed
numbers in sizes, viewBoxes, transforms, radii and widths either work or fail with one line."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import livesketch
from livesketch.errors import LiveSketchError

WEIRD = [
    "0",
    "-0",
    "1e-320",
    "5e-324",
    "1e-39",
    "1e-200",
    "1e300",
    "1e308",
    "1.8e308",
    "-1e300",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e",
    "--1",
    "1.2.3",
    "",
    " ",
    "+.5e-3",
    "3e38",
    "-7",
    "1e-7",
    "12345678901234567890",
    "0x10",
    "1,5",
]
PLAIN = ["1", "10", "64", "0.5", "128", "3", "-20", "200"]


def _number(rng: np.random.Generator) -> str:
    return str(rng.choice(WEIRD)) if rng.random() < 0.35 else str(rng.choice(PLAIN))


def _case(rng: np.random.Generator) -> str:
    n = lambda: _number(rng)  # noqa: E731
    root = f'width="{n()}" height="{n()}"' if rng.random() < 0.5 else ""
    if rng.random() < 0.7:
        root += f' viewBox="{n()} {n()} {n()} {n()}"'
    transform = rng.choice(
        [
            f"scale({n()})",
            f"translate({n()} {n()})",
            f"rotate({n()})",
            f"matrix({n()} {n()} {n()} {n()} {n()} {n()})",
            f"skewX({n()})",
            "",
        ]
    )
    shapes = [
        f'<circle cx="{n()}" cy="{n()}" r="{n()}" stroke-width="{n()}"/>',
        f'<ellipse cx="{n()}" cy="{n()}" rx="{n()}" ry="{n()}"/>',
        f'<rect x="{n()}" y="{n()}" width="{n()}" height="{n()}" rx="{n()}" fill="red"/>',
        f'<path d="M {n()} {n()} A {n()} {n()} {n()} 0 1 {n()} {n()} L {n()} {n()}" stroke-width="{n()}"/>',
        f'<path d="M {n()} {n()} C {n()} {n()} {n()} {n()} {n()} {n()}" stroke-width="{n()}" fill="blue"/>',
        f'<line x1="{n()}" y1="{n()}" x2="{n()}" y2="{n()}" stroke-width="{n()}"/>',
        f'<polygon points="{n()},{n()} {n()},{n()} {n()},{n()}" fill="green" stroke-width="{n()}"/>',
    ]
    body = "".join(rng.choice(shapes, size=int(rng.integers(1, 4))))
    return f'<svg xmlns="http://www.w3.org/2000/svg" {root}><g stroke="black" transform="{transform}">{body}</g></svg>'


def _round_trip(text: str) -> None:
    sketch = livesketch.load_svg(text)
    image = livesketch.render(sketch, size=16)
    assert np.isfinite(image.numpy()).all()
    svg = livesketch.static_animation(sketch, 2).to_svg()
    again = livesketch.load_animation(svg)
    assert again.num_frames == 2


def test_fuzzed_numbers_work_or_fail_in_one_line():
    rng = np.random.default_rng(20261215)
    crashes, refused = [], 0
    for _ in range(300):
        text = _case(rng)
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)  # numpy / svgpathtools warnings must not leak out
            try:
                _round_trip(text)
            except LiveSketchError as exc:
                refused += 1
                assert "\n" not in str(exc) and str(exc), text
            except Exception as exc:  # noqa: BLE001 - every other exception is the bug this test hunts
                crashes.append(f"{type(exc).__name__}: {exc} <- {text}")
    assert not crashes, "\n".join(crashes[:10])
    assert 30 < refused < 270  # the cases mix inputs that load and inputs that are refused


@pytest.mark.parametrize(
    "text",
    [
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 5e-324 5e-324">'
        '<path d="M0 0 L1 1" stroke="black"/></svg>',
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">'
        '<path d="M0 0 L1 1" stroke="black" stroke-width="1e-320"/></svg>',
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">'
        '<path d="M0 0 L1 1" stroke="black" stroke-width="1e-39"/></svg>',
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">'
        '<path d="M0 0 A 1e-200 1e-200 0 0 1 5 5" stroke="black"/></svg>',
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">'
        '<path d="M0 0 A 1e300 1e300 0 0 1 5 5" stroke="black"/></svg>',
    ],
    ids=["viewBox 5e-324", "width 1e-320", "width 1e-39", "radii 1e-200", "radii 1e300"],
)
def test_known_crashes_are_gone(text):
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        try:
            _round_trip(text)
        except LiveSketchError as exc:
            assert "\n" not in str(exc)
