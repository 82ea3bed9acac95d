"""Evaluation rows as a plain-text table for people: each animation, its still baseline beneath,
and with several animations their mean and standard error, the way the paper reports them."""

from __future__ import annotations

from typing import Any

from livesketch.metrics.report import mean_and_stderr

#: (header, row key, decimals); translation is shown as its largest excursion in % of the canvas
COLUMNS = (
    ("frames", "frames", 0),
    ("move%", "move_pct", 1),
    ("rot°", "rotation_max_deg", 1),
    ("scale", "scale", 3),
    ("local px", "residual_mean_px", 2),
    ("disp mean", "displacement_mean_px", 2),
    ("disp max", "displacement_max_px", 2),
    ("jitter px²", "jitter_px2", 3),
    ("loop px", "loop_error_px", 2),
    ("len drift", "length_drift", 3),
    ("CLIP", "clip_consistency", 3),
    ("X-CLIP", "xclip_alignment", 3),
)


def _cell(row: dict[str, Any], key: str, places: int) -> str:
    if key == "move_pct":
        value = (
            None
            if row.get("translation_max_px") is None
            else 100.0 * row["translation_max_px"] / row.get("canvas", 256)
        )
    else:
        value = row.get(key)
    return "-" if value is None else f"{value:.{places}f}"


def format_table(rows: list[dict[str, Any]], names: list[str]) -> str:
    """The table of ``rows`` labelled ``names``; the still baseline of each on the line below it."""
    lines = [[""] + [h for h, _, _ in COLUMNS]]
    for name, row in zip(names, rows):
        lines.append([name] + [_cell(row, k, p) for _, k, p in COLUMNS])
        lines.append(["  still"] + [_cell(row["still"], k, p) for _, k, p in COLUMNS])
    if len(rows) > 1:
        for label, part in (("mean", 0), ("± s.e.", 1), ("still mean", 2)):
            stats = mean_and_stderr([r["still"] for r in rows])[0] if part == 2 else mean_and_stderr(rows)[part]
            stats = {**stats, "canvas": rows[0].get("canvas", 256), "frames": None}
            lines.append([label] + [_cell(stats, k, p) for _, k, p in COLUMNS])
    widths = [max(len(line[i]) for line in lines) for i in range(len(lines[0]))]
    out = [
        "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(line, widths))) for line in lines
    ]
    return "\n".join(out)
