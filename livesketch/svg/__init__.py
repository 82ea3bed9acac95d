"""The input stage: an SVG document -> a Sketch of cubic Bezier strokes.

``load`` reads the document (``load_svg``) with ``path`` (path data -> cubic segments), ``style``
and ``css`` (presentation attributes and ``<style>`` sheets), ``clip`` (strokes cut at the canvas
edge) and ``keyframes`` (the keyframes of an animated SVG, read back by ``load_animation``);
``viewbox`` maps viewBox units onto the canvas, for the loader and the exporters alike.
"""
