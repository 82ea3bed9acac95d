"""Groups of a sketch: read from the file's top-level <g>, sanitised, capped, kept by the Sketch."""

from __future__ import annotations

import numpy as np
import pytest

import livesketch
from livesketch import groups
from livesketch.errors import SketchError
from livesketch.limits import LIMITS
from livesketch.svg.load import RENAMED_GROUPS, TOO_MANY_GROUPS

HEAD = (
    '<svg xmlns="http://www.w3.org/2000/svg" xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" '
    'viewBox="0 0 100 100">'
)


def path(x: float, colour: str = "black") -> str:
    return f'<path d="M {x} 10 L {x + 5} 40" stroke="{colour}"/>'


def scene(body: str) -> livesketch.Sketch:
    return livesketch.load_svg(HEAD + body + "</svg>")


def test_each_top_level_named_group_is_a_group_and_the_rest_form_one():
    sketch = scene(
        f'<g id="cat">{path(0)}<g id="paw">{path(5)}</g></g>{path(50)}'
        f'<g inkscape:label="mouse" id="g17">{path(70)}</g><g>{path(90)}</g>'
    )
    assert sketch.group_names == ("cat", "mouse")  # the label wins over the id; nested ids are not groups
    assert sketch.stroke_groups.tolist() == [0, 0, -1, 1, -1]
    assert [(n, s.tolist()) for n, s in sketch.groups()] == [("cat", [0, 1]), ("mouse", [3]), ("rest", [2, 4])]


def test_a_group_inside_an_anonymous_wrapper_is_top_level():
    # what livesketch's own outputs look like: the groups inside the shared-style <g>
    sketch = scene(f'<g fill="none"><g id="a">{path(0)}</g><g id="b">{path(50)}</g></g>')
    assert sketch.group_names == ("a", "b")
    assert [n for n, _ in sketch.groups()] == ["a", "b"]


def test_a_file_without_named_groups_is_ungrouped():
    sketch = livesketch.load_svg(_cat())
    assert sketch.group_names == () and sketch.groups() == []
    assert (sketch.stroke_groups == -1).all()


def _cat():
    from importlib import resources

    return str(resources.files("livesketch").joinpath("examples/cat.svg"))


@pytest.mark.parametrize(
    ("raw", "safe"),
    [
        ('"><script>alert(1)</script>', "script-alert-1-script"),
        ('it\'s a "cat"', "it-s-a-cat"),
        ("2 mice", "g-2-mice"),
        ("Ünïcode chât", "Unicode-chat"),
        ("&<>", "group"),
        ("   ", "group"),
        ("x" * 500, "x" * LIMITS.group_name),
        ("-lead-", "lead"),
    ],
)
def test_names_are_sanitised_to_a_safe_charset(raw, safe):
    assert groups.sanitise(raw) == safe
    assert groups.is_safe(groups.sanitise(raw))


def test_hostile_ids_are_sanitised_made_distinct_and_said_once():
    body = (
        f'<g id="&quot;&gt;&lt;img src=x onerror=alert(1)&gt;">{path(0)}</g>'
        f'<g id="cat">{path(20)}</g><g id="cat">{path(40)}</g><g id="rest">{path(60)}</g>{path(80)}'
    )
    sketch = scene(body)
    assert sketch.group_names == ("img-src-x-onerror-alert-1", "cat", "cat-2", "rest")
    assert sketch.rest_name == "rest-2"
    assert all(groups.is_safe(n) for n in sketch.group_names)
    assert RENAMED_GROUPS.format(n=2) in sketch.warnings
    assert not any("<" in w or "onerror" in w for w in sketch.warnings)


def test_thousands_of_groups_load_ungrouped_with_one_warning():
    many = LIMITS.groups * 300 + 200  # 5,000 groups of one stroke each
    sketch = scene("".join(f'<g id="g{k}">{path(k % 90)}</g>' for k in range(many)))
    assert sketch.num_strokes == many
    assert sketch.group_names == ()
    assert sketch.warnings.count(TOO_MANY_GROUPS) == 1


def test_ten_thousand_empty_groups_are_no_groups():
    sketch = scene("".join(f'<g id="g{k}"/>' for k in range(10_000)) + path(0))
    assert sketch.group_names == () and sketch.num_strokes == 1


def test_ten_thousand_groups_with_strokes_are_refused_in_one_line():
    with pytest.raises(SketchError) as err:
        scene("".join(f'<g id="g{k}">{path(1)}</g>' for k in range(10_000)))
    assert "\n" not in str(err.value) and "elements" in str(err.value)


def test_a_hidden_or_empty_group_is_dropped():
    sketch = scene(f'<g id="gone" display="none">{path(0)}</g><g id="empty"/><g id="kept">{path(50)}</g>')
    assert sketch.group_names == ("kept",)


def test_cut_strokes_stay_in_their_group():
    sketch = scene(f'<g id="edge"><path d="M -50 50 L 150 50" stroke="black"/></g><g id="in">{path(40)}</g>')
    assert sketch.group_names == ("edge", "in")
    assert sketch.stroke_groups[0] == 0


def test_with_groups_reorders_so_groups_are_consecutive():
    strokes = [np.array([[x, 0.0], [x, 1], [x, 2], [x, 3]]) for x in (0.0, 10, 20, 30)]
    sketch = livesketch.Sketch.from_strokes(strokes)
    grouped = sketch.with_groups(["b <x>", "a"], np.array([1, 0, 1, 0]))
    assert grouped.group_names == ("a", "b-x")
    assert grouped.stroke_groups.tolist() == [0, 0, 1, 1]
    assert grouped.points[::4, 0].tolist() == [0.0, 20.0, 10.0, 30.0]
    assert sketch.with_groups([], np.full(4, -1)).group_names == ()
    with pytest.raises(SketchError):
        sketch.with_groups(["a"], np.array([0, 1, 0, 0]))


@pytest.mark.parametrize(
    ("names", "assignment"),
    [
        (("a", "a"), [0, 1]),
        (("<b>",), [0, 0]),
        (("a",), [0, 5]),
        (("a", "b"), [0, 0]),  # group b has no stroke
        (("a", "b"), [0, 1, 0]),  # group a is not consecutive
    ],
)
def test_the_sketch_refuses_unsafe_or_broken_groups(names, assignment):
    n = len(assignment)
    strokes = [np.array([[float(k), 0.0], [k, 1], [k, 2], [k, 3]]) for k in range(n)]
    sketch = livesketch.Sketch.from_strokes(strokes)
    sketch.group_names, sketch.stroke_groups = names, np.array(assignment)
    with pytest.raises(SketchError) as err:
        sketch.validate()
    assert "\n" not in str(err.value)
