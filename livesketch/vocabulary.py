"""What a prior's declared vocabulary makes of a prompt, said before any run.

A prior may declare the motion phrases it was taught. A folder written by ``livesketch prior
train-toy`` (the shipped toy prior among them) does, in its ``training.json``: ``"vocabulary"``
maps each motion name to its phrase (``"right": "moving to the right"``). Every caption such a
prior was trained on named a subject and exactly one phrase, in one of four templates ("A cat
moving to the right.", "The cat is moving to the right.", "A cat is moving to the right.", "cat
moving to the right"), the subject drawn at random, made-up words among them. A folder without
that key (ModelScope, Wan, the tiny random checkpoint) declares nothing, and nothing is said.

How a prompt is read (:func:`read`; :func:`prompt_reading` for a prior by name, folder or object):

* Case, spacing and punctuation around a phrase do not matter: the prompt is lower-cased, an
  apostrophe is dropped ("doesn't" is one word) and every other run of characters that are
  neither letters nor digits separates words. ``, ; : . ! ?`` also end a clause and so break a
  phrase ("moving to the, right" is none).
* A phrase is found as a whole run of words anywhere in the prompt: the subject before it is free.
  Where two declared phrases start at the same word, the longer is taken.
* Only the declared phrases are read; no paraphrase is. The prior was taught the exact phrases
  and nothing else, so "moving right", "moves to the right", "turning clockwise" or "getting
  bigger" are said to be none of its phrases.
* Negation is not understood by the prior (no caption had one), so a phrase after a negation
  word in the same clause (one of :data:`NEGATIONS`; a clause ends at the punctuation above or
  at "but") is reported as negated: the prior reads the phrase all the same.
* Several phrases in one prompt are reported as such: the prior was taught one motion a caption.

The sentences are fixed text and the prior's own phrases; nothing of the prompt is repeated, so a
page may show them as they are. This module reads one small JSON file (again only when it
changed) and imports no model library: the page reads the prompt on every keystroke, the CLI
before the prior is loaded.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from livesketch.errors import PriorError

#: the file of a prior's folder that declares the vocabulary, and its key
VOCABULARY_FILE, VOCABULARY_KEY = "training.json", "vocabulary"
#: the toy prior's name (as livesketch.prior.toy.TOY; repeated so this module stays free of torch)
TOY = "toy"
#: words after which a phrase of the same clause is negated (apostrophes dropped)
NEGATIONS = frozenset(
    "not no never without nor neither dont doesnt isnt arent wasnt cant cannot wont stop stops stopped".split()
)
#: the tokens that end a clause: punctuation and "but"
_CLAUSE_ENDS = frozenset(",;:.!?") | {"but"}
_TOKENS = re.compile(r"[a-z0-9]+|[,;:.!?]")
_COUNTS = {2: "two", 3: "three", 4: "four", 5: "five", 6: "six", 7: "seven", 8: "eight", 9: "nine"}
#: the largest declaration file read (the shipped one is a few kB)
MAX_FILE_BYTES = 1_000_000
_cache: dict[Path, tuple[tuple[int, int], dict[str, str] | None]] = {}


def _words(text: str) -> list[str]:
    return _TOKENS.findall(text.lower().replace("'", "").replace("\u2019", ""))


def _is_phrase(text: str) -> bool:
    """Whether ``text`` is one or more words and nothing else (a phrase :func:`read` can find)."""
    words = _words(text)
    return bool(words) and all(w.isalnum() for w in words)


def prior_folder(prior: object) -> Path | None:
    """The folder of a prior name, folder or loaded prior (its ``name``); None for a Hub id."""
    name = prior if isinstance(prior, (str, Path)) else getattr(prior, "name", None)
    if name is None:
        return None
    if str(name) == TOY:
        return Path(str(resources.files("livesketch").joinpath("prior", "toy", "weights")))
    folder = Path(str(name)).expanduser()
    return folder if folder.is_dir() else None


def declared_vocabulary(prior: object) -> dict[str, str] | None:
    """Motion name -> phrase that ``prior`` declares (see the module's docstring), or None.

    PriorError (one line) when the folder's declaration is not such a mapping.
    """
    folder = prior_folder(prior)
    path = folder / VOCABULARY_FILE if folder is not None else None
    if path is None or not path.is_file():
        return None
    stat = path.stat()
    key = (stat.st_mtime_ns, stat.st_size)
    cached = _cache.get(path)
    if cached is None or cached[0] != key:
        cached = (key, _parse(path, stat.st_size))
        _cache[path] = cached
    return dict(cached[1]) if cached[1] is not None else None


def _parse(path: Path, size: int) -> dict[str, str] | None:
    wrong = PriorError(
        f"{path} must be JSON whose {VOCABULARY_KEY!r}, when present, maps motion names to phrases; fix or delete it"
    )
    if size > MAX_FILE_BYTES:
        raise wrong
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        raise wrong from None
    vocabulary = data.get(VOCABULARY_KEY) if isinstance(data, dict) else None
    if vocabulary is None:
        return None
    if not isinstance(vocabulary, dict) or not vocabulary:
        raise wrong
    if not all(isinstance(k, str) and isinstance(v, str) and _is_phrase(v) for k, v in vocabulary.items()):
        raise wrong
    return dict(vocabulary)


def example_prompt(vocabulary: dict[str, str]) -> str:
    """A prompt in ``vocabulary``: a subject and its first phrase, as the training captions were."""
    return f"A cat {next(iter(vocabulary.values()))}."


@dataclass(frozen=True)
class Reading:
    """A prompt read against a declared vocabulary.

    Attributes:
        vocabulary: motion name -> phrase, as declared.
        motions: the motions whose phrase the prompt names, in the prompt's order, each once.
        negated: those of ``motions`` whose phrase stands after a negation in its clause.
        empty: the prompt has no words.
    """

    vocabulary: dict[str, str]
    motions: tuple[str, ...] = ()
    negated: tuple[str, ...] = ()
    empty: bool = False

    @property
    def known(self) -> bool:
        """Whether the prompt names at least one declared phrase."""
        return bool(self.motions)

    def record(self) -> dict:
        """What ``run.json`` keeps (``prompt_reading``)."""
        return {"motions": list(self.motions), "negated": list(self.negated), "known": self.known}

    def _phrases(self, motions) -> list[str]:
        return [self.vocabulary[m] for m in motions]

    def sentence(self) -> str:
        """The reading in one line of fixed text and the prior's phrases (never the prompt's words)."""
        every = ", ".join(self.vocabulary.values())
        if self.empty:
            return f"This prior knows: {every}. Name a subject and one of them, e.g. {example_prompt(self.vocabulary)}"
        if not self.known:
            return f"This prior knows none of the phrases in the prompt; it knows: {every}."
        phrases = self._phrases(self.motions)
        if len(phrases) == 1:
            line = f"Understood: {phrases[0]}."
        else:
            count = _COUNTS.get(len(phrases), str(len(phrases)))
            line = (
                f"Understood {count} motions: {', '.join(phrases[:-1])} and {phrases[-1]}; this prior was taught "
                "one motion per prompt, so it may follow one more than the others or mix them: name one for a "
                "clear motion."
            )
        if self.negated:
            negated = " and ".join(f'"{p}"' for p in self._phrases(self.negated))
            line += (
                f" This prior does not understand negation: it reads {negated} as that motion all the same; "
                "name the motion you want instead."
            )
        return line


def read(prompt: str, vocabulary: dict[str, str]) -> Reading:
    """Which of ``vocabulary``'s phrases ``prompt`` names (the rules are in the module's docstring)."""
    tokens = _words(prompt)
    phrases = sorted(((_words(p), m) for m, p in vocabulary.items()), key=lambda pm: -len(pm[0]))
    motions: list[str] = []
    negated: list[str] = []
    negation = False
    i = 0
    while i < len(tokens):
        token = tokens[i]
        if token in _CLAUSE_ENDS:
            negation = False
            i += 1
            continue
        match = next((pm for pm in phrases if tokens[i : i + len(pm[0])] == pm[0]), None)
        if match is None:
            negation = negation or token in NEGATIONS
            i += 1
            continue
        words, motion = match
        if motion not in motions:
            motions.append(motion)
        if negation and motion not in negated:
            negated.append(motion)
        i += len(words)
    return Reading(dict(vocabulary), tuple(motions), tuple(negated), empty=not any(t.isalnum() for t in tokens))


def prompt_reading(prompt: str, prior: object) -> Reading | None:
    """``prompt`` read against ``prior``'s declared vocabulary; None when it declares none."""
    vocabulary = declared_vocabulary(prior)
    return read(prompt, vocabulary) if vocabulary is not None else None
