"""``livesketch eval --suite paper``: the paper's protocol over the sketches we have.

The folder holds the paper's released sketches and ``prompts.json`` (file name -> the authors'
prompt). Each sketch is animated with the chosen prior and recipe into ``OUT/<name>/`` (animate's
usual outputs), then evaluated from its ``animation.svg`` against the input sketch and its prompt;
the row goes to ``OUT/<name>/eval.json``. ``OUT/results.json`` (rows, mean, standard error) and
``OUT/results.txt`` (the table) are rewritten after every sketch.

Resumable: a sketch whose run finished (run.json, not cancelled) is not animated again, an
interrupted one continues from its checkpoint, and a row evaluated with the same models is reused.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from livesketch.errors import AnimationError
from livesketch.metrics.report import evaluate, mean_and_stderr
from livesketch.metrics.runs import RUN_JSON, read_input
from livesketch.metrics.table import format_table

PROMPTS_JSON = "prompts.json"
EVAL_JSON = "eval.json"


def paper_sketches(folder: str | Path, only: list[str] | None = None) -> list[tuple[Path, str]]:
    """(sketch file, prompt) pairs from ``folder/prompts.json``, sorted; ``only`` keeps those stems."""
    folder = Path(folder)
    index = folder / PROMPTS_JSON
    if not index.is_file():
        raise AnimationError(
            f"there is no {PROMPTS_JSON} in {folder}; give the folder of the paper's sketches with --sketches DIR"
        )
    try:
        prompts = json.loads(index.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        raise AnimationError(f"{index} is not readable JSON mapping sketch files to prompts") from None
    pairs = [
        (folder / name, text)
        for name, text in sorted(prompts.items())
        if isinstance(text, str) and (folder / name).is_file()
    ]
    if only:
        pairs = [p for p in pairs if p[0].stem in set(only)]
        if not pairs:
            raise AnimationError("none of the --only names is a sketch of the suite; give file names without .svg")
    return pairs


def _finished(folder: Path) -> bool:
    try:
        run = json.loads((folder / RUN_JSON).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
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
        cached = folder / EVAL_JSON
        if cached.is_file() and _finished(folder):
            row = json.loads(cached.read_text(encoding="utf-8"))
            if row.get("models") == self.models():
                return row
        if not _finished(folder):
            self.animate(sketch, prompt, folder)
        loaded = read_input(folder, prompt)
        row = evaluate(
            loaded.animation, prompt, reference=livesketch.load_svg(sketch), clip=self.clip, xclip=self.xclip
        )
        row["models"] = self.models()
        cached.write_text(json.dumps(row, indent=1) + "\n", encoding="utf-8")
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
            (self.out / "results.json").write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
            (self.out / "results.txt").write_text(format_table(rows, names) + "\n", encoding="utf-8")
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
