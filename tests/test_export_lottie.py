"""Lottie, dotLottie and CSS-SVG export: structure, geometry, timing, schema, read-back and the CLI."""

from __future__ import annotations

import json
import re
import zipfile

import numpy as np
import pytest

from livesketch import Animation, load_animation, load_svg
from livesketch.cli import main
from livesketch.export import dotlottie, lottie

SCHEMA = "@lottie-animation-community/lottie-specs/src/data/lottie.schema.json"


def sketch_512():
    """An open stroke, a filled closed stroke and a faint coloured one, drawn at half size, round."""
    return load_svg(
        '<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256" viewBox="0 0 512 512" '
        'stroke-linecap="round" stroke-linejoin="round">'
        '<path d="M 40 40 C 120 0 200 120 280 40 L 400 100" stroke="#ff0000" stroke-width="6" fill="none"/>'
        '<path d="M 100 300 L 200 300 L 150 400 Z" stroke="#000000" stroke-width="4" '
        'fill="#00ff00" fill-opacity="0.5"/>'
        '<path d="M 300 300 C 340 260 400 260 440 300" stroke="#0000ff" stroke-width="8" '
        'stroke-opacity="0.5" fill="none"/>'
        "</svg>"
    )


def moving(sketch, count: int = 5, fps: float = 4.0) -> Animation:
    """A travelling wave: every point moves differently, every frame differs."""
    t = np.arange(count)[:, None] / count
    dx = 10 * np.sin(2 * np.pi * t + sketch.points[None, :, 1] / 40)
    dy = 5 * np.cos(2 * np.pi * t) + 0 * dx
    return Animation(sketch, sketch.points[None] + np.stack([dx, dy], -1), fps=fps)


def groups(data: dict) -> list[dict]:
    """The stroke groups in stroke order (the file lists the top one first)."""
    return data["layers"][0]["shapes"][::-1]


def items(group: dict) -> dict[str, dict]:
    return {item["ty"]: item for item in group["it"]}


def test_document_layer_and_styles() -> None:
    sketch = sketch_512()
    data = moving(sketch).to_lottie()
    assert (data["w"], data["h"], data["fr"], data["ip"], data["op"]) == (256, 256, 4.0, 0, 5)
    assert len(data["layers"]) == 1 and data["layers"][0]["ty"] == 4
    layer = data["layers"][0]
    assert layer["ks"]["s"]["k"] == [50.0, 50.0] and layer["ks"]["p"]["k"] == [0.0, 0.0]  # 512 user units on 256 px
    assert [g["nm"] for g in groups(data)] == ["stroke 0", "stroke 1", "stroke 2"]
    kinds = [[item["ty"] for item in g["it"]] for g in groups(data)]
    assert kinds == [
        ["sh", "st", "tr"],
        ["sh", "st", "fl", "tr"],
        ["sh", "st", "tr"],
    ]  # the stroke is drawn over the fill
    strokes = [items(g)["st"] for g in groups(data)]
    assert [s["c"]["k"] for s in strokes] == [[1.0, 0.0, 0.0, 1], [0.0, 0.0, 0.0, 1], [0.0, 0.0, 1.0, 1]]
    assert [s["w"]["k"] for s in strokes] == [6.0, 4.0, 8.0]  # user units, as the SVG's stroke-width
    assert [s["o"]["k"] for s in strokes] == [100.0, 100.0, 50.0]
    assert all(s["lc"] == 2 and s["lj"] == 2 for s in strokes)  # round, as the SVG
    fill = items(groups(data)[1])["fl"]
    assert fill["c"]["k"] == [0.0, 1.0, 0.0, 1] and fill["o"]["k"] == 50.0 and fill["r"] == 1


def test_vertices_and_tangents_rebuild_every_cubic() -> None:
    """v + o and v' + i give back each segment's control points in user units (tangents relative)."""
    sketch = sketch_512()
    animation = moving(sketch)
    data = animation.to_lottie(precision=4)
    for s, group in enumerate(groups(data)):
        user = sketch.viewbox.to_user(animation.frames[:, sketch.offsets[s] : sketch.offsets[s + 1]])
        keys = items(group)["sh"]["ks"]["k"]
        for k in range(animation.num_frames):
            bez = keys[k]["s"][0]
            v, i, o = (np.array(bez[key]) for key in "vio")
            assert bez["c"] == bool(sketch.closed[s])
            ctrl = np.concatenate([v[:, None], (v + o)[:, None], np.roll(v + i, -1, axis=0)[:, None]], axis=1).reshape(
                -1, 2
            )
            if not bez["c"]:
                ctrl = ctrl[:-2]  # an open stroke ends on its last vertex
                assert np.all(i[0] == 0) and np.all(o[-1] == 0)
            np.testing.assert_allclose(ctrl, user[k], atol=2e-4)


def test_linear_keyframes_close_the_loop_and_discrete_holds() -> None:
    animation = moving(sketch_512())
    keys = items(groups(animation.to_lottie())[0])["sh"]["ks"]
    assert keys["a"] == 1 and [k["t"] for k in keys["k"]] == [0, 1, 2, 3, 4, 5]
    assert keys["k"][-1]["s"] == keys["k"][0]["s"] and keys["k"][1]["s"] != keys["k"][0]["s"]
    assert all(k["o"] == {"x": 0, "y": 0} and k["i"] == {"x": 1, "y": 1} for k in keys["k"][:-1])  # linear easing
    held = items(groups(animation.to_lottie(calc_mode="discrete"))[0])["sh"]["ks"]["k"]
    assert [k["t"] for k in held] == [0, 1, 2, 3, 4] and all(k["h"] == 1 for k in held)
    with pytest.raises(Exception, match="calc_mode"):
        animation.to_lottie(calc_mode="spline")


def test_still_strokes_are_written_once() -> None:
    sketch = sketch_512()
    frames = np.repeat(sketch.points[None], 4, axis=0)
    frames[:, : sketch.offsets[1]] += np.arange(4)[:, None, None]  # only stroke 0 moves
    data = Animation(sketch, frames).to_lottie()
    assert [items(g)["sh"]["ks"]["a"] for g in groups(data)] == [1, 0, 0]


def test_canvas_follows_the_document_and_its_aspect_rule() -> None:
    sketch = load_svg(
        '<svg xmlns="http://www.w3.org/2000/svg" width="400" height="300" viewBox="10 0 200 100" '
        'preserveAspectRatio="xMidYMin meet">'
        '<path d="M 20 20 L 200 90" stroke="black"/></svg>'
    )
    layer = Animation(sketch, sketch.points[None]).to_lottie()
    assert (layer["w"], layer["h"]) == (400, 300)
    ks = layer["layers"][0]["ks"]
    assert ks["s"]["k"] == [200.0, 200.0] and ks["p"]["k"] == [-20.0, 0.0]  # scale 2, centred in x, top in y


@pytest.mark.parametrize("calc_mode", ["linear", "discrete"])
def test_validates_against_the_lottie_spec_schema(calc_mode: str, npm_file) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    validator = jsonschema.Draft202012Validator(json.loads(npm_file(SCHEMA).read_text()))
    sketch = sketch_512()
    data = json.loads(lottie.to_json(moving(sketch), calc_mode=calc_mode))
    assert [e.message for e in validator.iter_errors(data)] == []
    still = Animation(sketch, sketch.points[None]).to_lottie()
    assert [e.message for e in validator.iter_errors(still)] == []
    del items(groups(data)[0])["st"]["w"]  # the schema does catch a broken file
    assert list(validator.iter_errors(data))


def test_dotlottie_holds_the_manifest_and_the_animation(tmp_path) -> None:
    animation = moving(sketch_512())
    path = dotlottie.write(animation, tmp_path / "a.lottie")
    with zipfile.ZipFile(path) as zf:
        assert sorted(zf.namelist()) == ["animations/animation.json", "manifest.json"]
        manifest = json.loads(zf.read("manifest.json"))
        assert manifest["version"] == "2" and manifest["animations"] == [{"id": "animation"}]
        assert zf.read("animations/animation.json").decode() == lottie.to_json(animation)
        assert all(info.compress_type == zipfile.ZIP_DEFLATED for info in zf.infolist())
    assert dotlottie.dotlottie(animation) == path.read_bytes()  # same animation, same bytes


@pytest.mark.parametrize("calc_mode", ["linear", "discrete"])
def test_css_svg_keyframes_and_read_back(calc_mode: str) -> None:
    animation = moving(sketch_512())
    text = animation.to_css_svg(calc_mode=calc_mode)
    blocks = re.findall(r"@keyframes (ls[0-9a-f]{8}-\d+)\{(.*?)\}\n", text)
    assert len(blocks) == 3 and "<animate" not in text
    offsets = re.findall(r"([\d.]+)%\{d:path", blocks[0][1])
    assert offsets == ["0", "20", "40", "60", "80", "100"]
    timing = "linear" if calc_mode == "linear" else "step-end"
    assert f"#{blocks[0][0]}{{animation:{blocks[0][0]} 1.25s {timing} infinite}}" in text
    back = load_animation(text)
    assert back.num_frames == 5 and back.fps == pytest.approx(4.0) and back.info["calc_mode"] == calc_mode
    assert np.abs(back.frames - animation.frames).max() <= 0.01 and back.sketch.warnings == []
    other = Animation(animation.sketch, animation.frames[::-1].copy(), fps=4).to_css_svg(calc_mode=calc_mode)
    assert re.findall(r"@keyframes (ls[0-9a-f]{8})", other)[0] != blocks[0][0][:10]  # no clash when inlined together


def test_save_writes_animation_json_beside_the_svg(tmp_path) -> None:
    out = moving(sketch_512()).save(tmp_path, frames=False, gif=False, mp4=False, dotlottie=True, css=True)
    assert {k: p.name for k, p in out.items()} == {
        "svg": "animation.svg",
        "lottie": "animation.json",
        "dotlottie": "animation.lottie",
        "css": "animation_css.svg",
    }
    assert json.loads(out["lottie"].read_text())["op"] == 5


def test_cli_export_converts_to_every_format(tmp_path, capsys) -> None:
    animation = moving(sketch_512())
    source = animation.write_svg(tmp_path / "animation.svg", calc_mode="discrete")
    for fmt, name in [
        ("lottie", "a.json"),
        ("dotlottie", "a.lottie"),
        ("css", "a.svg"),
        ("gif", "a.gif"),
        ("frames", "frames"),
    ]:
        assert main(["export", str(source), "--to", fmt, "-o", str(tmp_path / "out" / name), "--size", "32"]) == 0
    assert capsys.readouterr().out.split() == [
        str(tmp_path / "out" / n) for n in ("a.json", "a.lottie", "a.svg", "a.gif", "frames")
    ]
    data = json.loads((tmp_path / "out" / "a.json").read_text())
    assert data["layers"][0]["shapes"][0]["it"][0]["ks"]["k"][0]["h"] == 1  # discrete input, held keyframes
    assert len(list((tmp_path / "out" / "frames").glob("frame_*.svg"))) == 5
    linear = json.loads(lottie.to_json(load_animation(tmp_path / "out" / "a.svg"), calc_mode="linear"))
    assert (
        main(
            [
                "export",
                str(tmp_path / "out" / "a.svg"),
                "--to",
                "lottie",
                "--calc-mode",
                "linear",
                "-o",
                str(tmp_path / "l.json"),
            ]
        )
        == 0
    )
    assert json.loads((tmp_path / "l.json").read_text()) == linear  # a CSS SVG converts too
    assert main(["export", str(tmp_path / "missing.svg"), "--to", "lottie", "-o", str(tmp_path / "x.json")]) == 2
    assert capsys.readouterr().err.startswith("livesketch: error:")
