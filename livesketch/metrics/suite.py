"""``livesketch eval --suite paper``: the paper's protocol over the sketches we have.

The folder holds the paper's released sketches and ``prompts.json`` (file name -> the authors'
prompt). Each sketch is animated with the chosen prior and recipe into ``OUT/<name>/`` (animate's
usual outputs), then evaluated from its ``animation.svg`` against the input sketch and its prompt;
the row goes to ``OUT/<name>/eval.json``. ``OUT/results.json`` (rows, mean, standard error) and
``OUT/results.txt`` (the table) are rewritten after every sketch.

Resumable: a sketch whose run finished (run.json, not cancelled) is not animated again, an
interrupted one continues from its checkpoint, and a row evaluated with the same models is reused.

Bounds: every sketch prompts.json names must lie inside the folder (no ``..``, no absolute path, no
link out of it), or the suite stops in one line before anything runs. In OUT nothing is read or
written through a link: ``OUT/<name>`` being a link stops the suite, the results files replace a
link rather than write through it (:mod:`livesketch.files`).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from livesketch.errors import AnimationError, one_line
from livesketch.files import UnreadableFile, read_capped, read_inside, write_replacing
from livesketch.metrics.report import evaluate, mean_and_stderr
from livesketch.metrics.runs import MAX_RUN_JSON_BYTES, RUN_JSON, read_input
from livesketch.metrics.table import format_table

PROMPTS_JSON = "prompts.json"
EVAL_JSON = "eval.json"
#: the largest prompts.json read (the paper's is 2 kB) and the largest eval.json read back
MAX_PROMPTS_BYTES = 1_000_000
MAX_EVAL_JSON_BYTES = 1_000_000


def paper_sketches(folder: str | Path, only: list[str] | None = None) -> list[tuple[Path, str]]:
    """(sketch file, prompt) pairs from ``folder/prompts.json``, sorted; ``only`` keeps those stems."""
    folder = Path(folder)
    index = folder / PROMPTS_JSON
    if not index.is_file():
        raise AnimationError(
            f"there is no {PROMPTS_JSON} in {folder}; give the folder of the paper's sketches with --sketches DIR"
        )
    prompts = _prompts(index)
    root = folder.resolve()
    pairs = [
        (path, text)
        for path, text in sorted(((_inside(root, name, index), text) for name, text in prompts.items()), key=_first)
        if isinstance(text, str) and path.is_file()
    ]
    if only:
        pairs = [p for p in pairs if p[0].stem in set(only)]
        if not pairs:
            raise AnimationError("none of the --only names is a sketch of the suite; give file names without .svg")
    return pairs


def _prompts(index: Path) -> dict:
    """prompts.json's mapping, read with a size cap; one line when it is not a JSON object."""
    try:
        prompts = json.loads(read_capped(index, MAX_PROMPTS_BYTES).decode("utf-8"))
    except (UnreadableFile, ValueError, RecursionError):
        prompts = None
    if not isinstance(prompts, dict):
        raise AnimationError(f"{index} is not readable JSON mapping sketch files to prompts")
    return prompts


def _inside(root: Path, name: str, index: Path) -> Path:
    """The sketch ``name`` of prompts.json, resolved; AnimationError when it leads out of ``root``."""
    try:
        path = (root / name).resolve()
    except (OSError, ValueError):  # a NUL, a name too long
        path = None
    if path is None or not path.is_relative_to(root) or path == root:
        raise AnimationError(
            f"{index} names {one_line(repr(name), 80)}, which is not a file inside {root}; "
            "list only the file names of sketches in that folder"
        )
    return path


def _json_inside(out: Path, path: Path, max_bytes: int) -> Any:
    """The JSON of a file the suite wrote below ``out``, or None (missing, behind a link, malformed)."""
    data = read_inside(out, path, max_bytes)
    try:
        return json.loads(data) if data is not None else None
    except (ValueError, RecursionError):
        return None


def _refuse_links(folder: Path) -> None:
    """AnimationError when ``folder`` or anything in it is a symbolic link: the run would read or write through it."""
    found = [folder] if folder.is_symlink() else []
    for parent, dirs, names in [] if found else os.walk(folder):
        found += [Path(parent, name) for name in dirs + names if os.path.islink(os.path.join(parent, name))]
    if found:
        raise AnimationError(f"{found[0]} is a symbolic link in the suite's results; remove it or use another -o")


def _first(pair: tuple) -> Any:
    """Sort key: the sketch's path (the prompts may be of any JSON type)."""
    return pair[0]


def _finished(out: Path, folder: Path) -> bool:
    """Whether ``folder`` holds a finished (not cancelled) run, by its run.json read without following links."""
    run = _json_inside(out, folder / RUN_JSON, MAX_RUN_JSON_BYTES)
    return isinstance(run, dict) and not run.get("cancelled", True)


@dataclass
class Suite:
    """How to run the suite: the animate settings, the prior, and the scorers (None = not scored)."""

    out: Path
    animate: Callable[[Path, str, Path], Any]
    clip: Any = None
    xclip: Any = None

    def models(self) -> dict[str, str | None]:
        return {"clip": getattr(self.clip, "name", None), "xclip": getattr(self.xclip, "name", None)}

    def row(self, sketch: Path, prompt: str) -> dict[str, Any]:
        """Animate (unless done) and evaluate one sketch, reusing a row made with the same models."""
        import livesketch

        folder = self.out / sketch.stem
        _refuse_links(folder)
        cached = folder / EVAL_JSON
        row = _json_inside(self.out, cached, MAX_EVAL_JSON_BYTES)
        if isinstance(row, dict) and _finished(self.out, folder) and row.get("models") == self.models():
            return row
        if not _finished(self.out, folder):
            self.animate(sketch, prompt, folder)
        loaded = read_input(folder, prompt)
        row = evaluate(
            loaded.animation, prompt, reference=livesketch.load_svg(sketch), clip=self.clip, xclip=self.xclip
        )
        row["models"] = self.models()
        write_replacing(cached, json.dumps(row, indent=1) + "\n")
        return row

    def run(self, pairs: list[tuple[Path, str]], progress: Callable[[int], None] = lambda done: None) -> dict[str, Any]:
        """Every sketch in turn; the results files are rewritten after each."""
        self.out.mkdir(parents=True, exist_ok=True)
        rows, names = [], []
        for done, (sketch, prompt) in enumerate(pairs, 1):
            rows.append(self.row(sketch, prompt))
            names.append(sketch.stem)
            mean, stderr = mean_and_stderr(rows)
            results = {"rows": dict(zip(names, rows)), "mean": mean, "stderr": stderr, "count": len(rows)}
            write_replacing(self.out / "results.json", json.dumps(results, indent=1) + "\n")
            write_replacing(self.out / "results.txt", format_table(rows, names) + "\n")
            progress(done)
        return results


def paper_animate(
    prior: str | None, steps: int | None, device: str = "auto", **settings: Any
) -> Callable[[Path, str, Path], Any]:
    """``animate`` with AnimateConfig's recipe (``steps`` and other ``settings`` if given) and ``prior``.

    The prior is loaded by animate for each sketch, exactly as ``livesketch animate`` loads it (a
    minute for ModelScope, against about half an hour of optimisation per sketch).
    """

    def run(sketch: Path, prompt: str, folder: Path) -> Any:
        from livesketch.optim.animate import animate
        from livesketch.optim.config import AnimateConfig

        config = AnimateConfig(device=device, steps=steps, **settings)
        return animate(sketch, prompt, prior=prior, config=config, out_dir=folder, resume=True)

    return run
