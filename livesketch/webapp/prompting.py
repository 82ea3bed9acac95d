"""What the page says about the prompt for the chosen prior: the line below the prompt and prior choice, the
placeholder, the examples' prompts and the empty-prompt hint.

A prior that declares a vocabulary (:mod:`livesketch.vocabulary`: the toy priors) gets prompts made
of its phrases, and the line says what it makes of the prompt as it is typed. Any other prior
(ModelScope, Wan) gets the paper's kind of prompt, a sentence about the subject ("The cat is
playing." is the paper's prompt for its cat), and nothing is said of how it reads one. Fit takes
no prompt and is told nothing either.
"""

from __future__ import annotations

import json
from pathlib import Path

from livesketch import vocabulary
from livesketch.errors import LiveSketchError
from livesketch.vocabulary import declared_vocabulary, read
from livesketch.webapp import views
from livesketch.webapp.runs import FIT

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: the example prompt for a prior without a declared vocabulary (the paper's, for its cat)
PAPER_EXAMPLE = "The cat is playing."


def prior_vocabulary(name: str) -> dict[str, str] | None:
    """The vocabulary the prior ``name`` (a RunRequest's prior) declares; None for fit, for a prior
    that declares none, and for a broken declaration (the run itself says what is wrong)."""
    if name == FIT:
        return None
    try:
        return declared_vocabulary(name)
    except LiveSketchError:
        return None


def example_prompt(words: dict[str, str] | None) -> str:
    """A prompt the prior takes: a subject and its first phrase, or the paper's prompt."""
    return vocabulary.example_prompt(words) if words else PAPER_EXAMPLE


def reading_line(prompt: object, words: dict[str, str] | None) -> str:
    """The line below the prompt and prior choice: what the declared vocabulary makes of ``prompt`` (fixed
    sentences, see livesketch.vocabulary); empty for a prior that declares none, and while the box
    is empty (the placeholder holds an example in the prior's words, the vocabulary box lists them)."""
    if words is None or not isinstance(prompt, str):
        return ""
    reading = read(prompt, words)
    if reading.empty:
        return ""
    plain = reading.known and not reading.negated and len(reading.motions) == 1
    return views.message(reading.sentence(), "info" if plain else "error")


def _subject(name: str) -> str:
    return Path(name).stem.replace("_", " ")


def example_rows(words: dict[str, str] | None) -> list[list[str]]:
    """[svg path, prompt] for each of the project's example sketches: the paper's kind of prompt
    (examples/prompts.json), or, for a declared vocabulary, "A {subject} {phrase}." with the motion
    examples/motions.json gives the sketch (the vocabulary's motions in turn where it has not that one)."""
    prompts = _read(EXAMPLES / "prompts.json")
    motions = _read(EXAMPLES / "motions.json")
    names = [name for name in sorted(prompts) if (EXAMPLES / name).is_file()]
    if not words:
        return [[str(EXAMPLES / name), prompts[name]] for name in names]
    order = list(words)
    return [
        [str(EXAMPLES / name), f"A {_subject(name)} {words.get(motions.get(name), words[order[i % len(order)]])}."]
        for i, name in enumerate(names)
    ]


def _read(path: Path) -> dict[str, str]:
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
