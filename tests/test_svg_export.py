"""Animation export: the animated SVG's structure, frame SVGs, GIF/MP4, resampling, validation."""

from __future__ import annotations

import re

import imageio.v2 as imageio_v2
import imageio.v3 as iio
import numpy as np
import pytest
from lxml import etree

from livesketch import Animation, AnimationError, Sketch, SketchError, load_animation, load_svg, static_animation

SVG = "{http://www.w3.org/2000/svg}"


def example_sketch() -> Sketch:
    body = """
    <path d="M 20 20 C 60 0 100 60 140 20 L 200 60" stroke="#ff0000" stroke-width="3" fill="none"/>
    <path d="M 40 150 L 120 150 L 80 220 Z" stroke="#000000" stroke-width="2" fill="#00ff00" fill-opacity="0.5"/>
    <path d="M 150 150 C 170 130 200 130 220 150" stroke="#0000ff" stroke-width="4" \
stroke-opacity="0.5" fill="none"/>"""
    return load_svg(
        f'<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256" viewBox="0 0 256 256">{body}</svg>'
    )


def moving(sketch: Sketch, count: int = 6) -> Animation:
    t = np.arange(count) / count
    shift = np.stack([10 * np.sin(2 * np.pi * t), 5 * np.cos(2 * np.pi * t)], axis=1)
    return Animation(sketch, sketch.points[None] + shift[:, None, :], fps=4)


def commands(d: str) -> str:
    return "".join(re.findall(r"[A-Za-z]", d))


def parse(text: str) -> etree._Element:
    return etree.fromstring(text.encode())


def test_animated_svg_structure() -> None:
    sketch = example_sketch()
    animation = moving(sketch)
    root = parse(animation.to_svg())
    paths = root.findall(f".//{SVG}path")
    assert len(paths) == sketch.num_strokes
    for s, path in enumerate(paths):
        anim = path.findall(f"{SVG}animate")
        assert len(anim) == 1
        a = anim[0]
        assert a.get("attributeName") == "d" and a.get("repeatCount") == "indefinite"
        assert a.get("calcMode") == "linear" and a.get("dur") == "1.5s"  # 6 frames at 4 fps
        values = a.get("values").split(";")
        assert len(values) == animation.num_frames + 1 and values[-1] == values[0]  # loop closed
        assert path.get("d") == values[0]  # viewers without SMIL show the first frame
        structure = {commands(v) for v in values}
        assert len(structure) == 1  # identical command structure in every value
        (cmds,) = structure
        assert cmds == cmds.upper() and cmds.startswith("MC")  # absolute M ... C
        segments = int(sketch.segments_per_stroke()[s])
        assert cmds == "M" + "C" * segments + ("Z" if sketch.closed[s] else "")
    group = root.find(f"{SVG}g")
    assert group.get("stroke-linecap") == "round" and group.get("stroke-linejoin") == "round"


def test_values_match_frames_and_keep_style() -> None:
    sketch = example_sketch()
    animation = moving(sketch)
    root = parse(animation.to_svg())
    paths = root.findall(f".//{SVG}path")
    assert [p.get("stroke") for p in paths] == ["#ff0000", "#000000", "#0000ff"]
    assert [p.get("stroke-width") for p in paths] == ["3", "2", "4"]
    assert paths[1].get("fill") == "#00ff00" and paths[1].get("fill-opacity") == "0.5"
    assert paths[2].get("stroke-opacity") == "0.5" and paths[0].get("fill") is None
    for k in (0, 3):
        numbers = [
            float(v) for v in re.findall(r"-?\d+\.\d+", paths[0].find(f"{SVG}animate").get("values").split(";")[k])
        ]
        np.testing.assert_allclose(numbers, animation.frames[k, : sketch.offsets[1]].ravel(), atol=0.005)


def test_closed_strokes_write_the_closing_cubic_then_z() -> None:
    sketch = example_sketch()
    animation = moving(sketch)
    path = parse(animation.to_svg()).findall(f".//{SVG}path")[1]
    for value in path.find(f"{SVG}animate").get("values").split(";"):
        numbers = [float(v) for v in re.findall(r"-?\d+\.\d+", value)]
        assert value.endswith(" Z")
        assert numbers[-2:] == numbers[:2]  # the last cubic ends on the first point


def test_discrete_mode_is_a_flipbook_of_f_values() -> None:
    animation = moving(example_sketch())
    a = parse(animation.to_svg(calc_mode="discrete")).find(f".//{SVG}animate")
    assert a.get("calcMode") == "discrete"
    assert len(a.get("values").split(";")) == animation.num_frames
    with pytest.raises(AnimationError):
        animation.to_svg(calc_mode="spline")


@pytest.mark.parametrize("precision", [0, 2, 4])
def test_precision(precision: int) -> None:
    text = moving(example_sketch()).to_svg(precision=precision)
    values = parse(text).find(f".//{SVG}animate").get("values")
    numbers = re.findall(r"-?[\d.]+", values)
    decimals = {len(n.split(".")[1]) if "." in n else 0 for n in numbers}
    assert decimals == {precision}
    assert "-0.00" not in text


def test_frame_svgs_are_static_and_reload_to_each_frame(tmp_path) -> None:
    animation = moving(example_sketch())
    paths = animation.write_frames(tmp_path / "frames")
    assert [p.name for p in paths] == [f"frame_{i:03d}.svg" for i in range(animation.num_frames)]
    for i, path in enumerate(paths):
        text = path.read_text()
        assert "<animate" not in text
        assert np.abs(load_svg(path).points - animation.frames[i]).max() <= 1e-2


def test_load_animation_reads_back_linear_and_discrete() -> None:
    animation = moving(example_sketch())
    for mode in ("linear", "discrete"):
        back = load_animation(animation.to_svg(calc_mode=mode))
        assert back.num_frames == animation.num_frames
        assert back.fps == pytest.approx(animation.fps)
        assert np.abs(back.frames - animation.frames).max() <= 1e-2


def test_save_writes_every_output(tmp_path) -> None:
    animation = moving(example_sketch())
    out = animation.save(tmp_path / "run", size=64)
    assert set(out) == {"svg", "lottie", "frames", "gif", "mp4"}
    assert out["svg"].name == "animation.svg" and len(list(out["frames"].glob("frame_*.svg"))) == animation.num_frames
    assert out["lottie"] == tmp_path / "run" / "animation.json"
    only_svg = animation.save(tmp_path / "svg_only", frames=False, gif=False, mp4=False, lottie=False)
    assert set(only_svg) == {"svg"} and not (tmp_path / "svg_only" / "frames").exists()


def test_gif_and_mp4_frames_on_white(tmp_path) -> None:
    animation = moving(example_sketch())
    gif = iio.imread(animation.write_gif(tmp_path / "a.gif", size=64))
    assert gif.shape[:3] == (animation.num_frames, 64, 64)
    assert (gif[:, 0, 0, :3] == 255).all()  # white background, not transparent black
    assert not np.array_equal(gif[0], gif[1])  # the frames move
    reader = imageio_v2.get_reader(animation.write_mp4(tmp_path / "a.mp4", size=64), format="FFMPEG")
    frames = [f for f in reader]
    reader.close()
    assert len(frames) == animation.num_frames and frames[0].shape == (64, 64, 3)
    assert frames[0][0, 0].min() > 240


def test_video_keeps_document_aspect(tmp_path) -> None:
    sketch = load_svg(
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 200 100">'
        '<path d="M 10 10 L 190 90" stroke="black"/></svg>'
    )
    gif = iio.imread(static_animation(sketch, 2).write_gif(tmp_path / "w.gif", size=64))
    assert gif.shape[1:3] == (32, 64)


def test_resample_is_smooth_periodic_and_keeps_duration() -> None:
    sketch = example_sketch()
    count = 8
    t = np.arange(count) / count
    wave = 10 * np.sin(2 * np.pi * t)
    animation = Animation(sketch, sketch.points[None] + np.stack([wave, 0 * wave], 1)[:, None], fps=8)
    fine = animation.resample(32)
    assert (
        fine.num_frames == 32 and fine.fps == pytest.approx(32) and fine.duration == pytest.approx(animation.duration)
    )
    np.testing.assert_allclose(fine.frames[::4], animation.frames, atol=1e-9)  # passes through keyframes
    truth = 10 * np.sin(2 * np.pi * np.arange(32) / 32)
    spline_err = np.abs(fine.frames[:, 0, 0] - sketch.points[0, 0] - truth).max()
    linear = np.interp(np.arange(32) / 4, np.arange(count + 1), np.append(wave, wave[0]))
    linear_err = np.abs(linear - truth).max()
    assert spline_err < linear_err / 3  # smoother than piecewise-linear
    # periodic: the frames after the last keyframe head back towards the first
    assert abs(fine.frames[-1, 0, 0] - sketch.points[0, 0] - truth[-1]) < 0.2
    assert np.array_equal(animation.resample(count).frames, animation.frames)
    with pytest.raises(AnimationError):
        animation.resample(0)


def test_animation_validates_frames_and_fps() -> None:
    sketch = example_sketch()
    with pytest.raises(AnimationError):
        Animation(sketch, np.zeros((3, sketch.num_points + 1, 2)))
    bad = np.repeat(sketch.points[None], 2, axis=0)
    bad[1, 0, 0] = np.nan
    with pytest.raises(AnimationError):
        Animation(sketch, bad)
    with pytest.raises(AnimationError):
        Animation(sketch, bad[:1], fps=0)
    with pytest.raises(AnimationError):
        static_animation(sketch, 2).frame_svg(5)


def test_static_animation_and_tensor_frames() -> None:
    torch = pytest.importorskip("torch")
    sketch = example_sketch()
    still = static_animation(sketch, 4)
    assert still.num_frames == 4 and np.array_equal(still.frames[3], sketch.points)
    tensor = torch.tensor(still.frames, requires_grad=True)
    assert np.array_equal(Animation(sketch, tensor * 1).frames, still.frames)


def test_bad_colour_values_are_refused() -> None:
    sketch = example_sketch()
    sketch.colors[0, 0] = np.nan
    with pytest.raises(AnimationError, match="colour"):
        static_animation(sketch, 1).to_svg()


@pytest.mark.parametrize(
    "text, seconds", [("3s", 3.0), ("2500ms", 2.5), ("0:03", 3.0), ("00:01:02.5", 62.5), ("1.5", 1.5), ("0.1min", 6.0)]
)
def test_clock_values(text: str, seconds: float) -> None:
    from livesketch.animation import parse_clock

    assert parse_clock(text) == pytest.approx(seconds)
    assert parse_clock("soon") is None


def test_load_animation_refuses_inconsistent_keyframes() -> None:
    head = '<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256"><g stroke="black" fill="none">'
    mismatch = head + (
        '<path d="M 0 0 C 1 1 2 2 3 3">'
        '<animate attributeName="d" dur="1s" values="M 0 0 C 1 1 2 2 3 3;M 0 0 L 5 5 L 6 6"/></path></g></svg>'
    )
    with pytest.raises(SketchError, match="keyframe 1"):
        load_animation(mismatch)
    counts = (
        head
        + '<path d="M 0 0 L 1 1"><animate attributeName="d" dur="1s" values="M 0 0 L 1 1;M 0 0 L 2 2"/></path>'
        + (
            '<path d="M 5 5 L 6 6">'
            '<animate attributeName="d" dur="1s" values="M 5 5 L 6 6;M 5 5 L 7 7;M 5 5 L 8 8"/></path></g></svg>'
        )
    )
    with pytest.raises(SketchError, match="numbers of keyframes"):
        load_animation(counts)


def test_load_animation_keeps_still_paths_still() -> None:
    text = (
        '<svg xmlns="http://www.w3.org/2000/svg" width="256" height="256"><g stroke="black" fill="none">'
        '<path d="M 0 0 L 1 1">'
        '<animate attributeName="d" dur="2s" values="M 0 0 L 1 1;M 0 0 L 2 2;M 0 0 L 1 1"/></path>'
        '<path d="M 5 5 L 6 6"/></g></svg>'
    )
    back = load_animation(text)
    assert back.num_frames == 2 and back.fps == pytest.approx(1.0)  # 2 intervals over 2 s; loop repeat dropped
    np.testing.assert_allclose(back.frames[:, 4:], np.repeat(back.sketch.points[None, 4:], 2, axis=0))
    np.testing.assert_allclose(back.frames[1, 3], [2, 2])
