"""A prompt read against the prior's declared vocabulary (livesketch.vocabulary): what is understood,
what is not, and nothing at all for a prior that declares none (the CLI and API: test_cli_animate.py;
the page: test_app_server.py and test_app_browser.py)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from livesketch.errors import PriorError
from livesketch.prior.toy.world import MOTIONS as WORLD
from livesketch.prior.toy.world import RIGID, TEMPLATES
from livesketch.vocabulary import declared_vocabulary, prior_folder, prompt_reading, read

TOY = declared_vocabulary("toy")
#: the motions the shipped weights were trained on (the six stages drew the nine rigid ones)
MOTIONS = {name: WORLD[name] for name in RIGID}
EVERY = ", ".join(MOTIONS.values())


def test_the_toy_prior_declares_the_phrases_it_was_trained_on():
    assert TOY == MOTIONS
    assert json.loads((prior_folder("toy") / "training.json").read_text())["vocabulary"] == TOY


@pytest.mark.parametrize("motion", list(MOTIONS))
def test_each_phrase_is_understood_in_every_training_template(motion):
    for template in TEMPLATES:
        reading = read(template.format(subject="sapceship", phrase=MOTIONS[motion]), TOY)
        assert reading.motions == (motion,) and reading.known and not reading.negated
        assert reading.sentence() == f"Understood: {MOTIONS[motion]}."
        assert reading.record() == {"motions": [motion], "negated": [], "known": True}


def test_case_spacing_and_punctuation_around_a_phrase_do_not_matter():
    for prompt in (
        "  THE CAT   is Moving To\tThe RIGHT!!! ",
        "a cat: moving-to-the-right",
        "(cat) moving to the right",
    ):
        assert read(prompt, TOY).motions == ("right",), prompt
    assert read("A cat moving to the, right.", TOY).motions == ()  # punctuation inside a phrase breaks it


@pytest.mark.parametrize(
    "prompt",
    [
        "A cat moving right.",
        "The cat moves to the right.",
        "A cat going left.",
        "A wheel turning clockwise.",
        "A wheel rotating counter-clockwise.",
        "A balloon getting bigger.",
        "A rocket moving upward.",
        "A horse galloping, its legs stretching.",
        "A fish swimming, swishing its tail from side to side.",
    ],
)
def test_paraphrases_are_none_of_its_phrases_and_the_message_lists_them(prompt):
    reading = read(prompt, TOY)
    assert not reading.known and reading.motions == ()
    assert reading.sentence() == f"This prior knows none of the phrases in the prompt; it knows: {EVERY}."


def test_the_sentences_never_repeat_the_prompt():
    for prompt in ("A zqxw moving up.", "A zqxw galloping.", "A zqxw not growing.", "A zqxw growing and shrinking."):
        assert "zqxw" not in read(prompt, TOY).sentence()


@pytest.mark.parametrize(
    "prompt, motion",
    [
        ("A fish not moving to the right.", "right"),
        ("A balloon without growing.", "growing"),
        ("The cat is never staying still.", "still"),
        ("A star that doesn't stop rotating clockwise.", "clockwise"),
        ("NO shrinking!", "shrinking"),
    ],
)
def test_a_negated_phrase_is_said_to_be_read_as_the_motion_all_the_same(prompt, motion):
    reading = read(prompt, TOY)
    assert reading.motions == (motion,) and reading.negated == (motion,) and reading.known
    sentence = reading.sentence()
    assert "does not understand negation" in sentence and f'reads "{MOTIONS[motion]}" as that motion' in sentence
    assert reading.record()["negated"] == [motion]


def test_a_negation_reaches_the_end_of_its_clause_only():
    reading = read("A fish moving to the left, not moving to the right.", TOY)
    assert reading.motions == ("left", "right") and reading.negated == ("right",)
    assert read("A bud, not open but growing.", TOY).negated == ()
    assert read("A cat not moving. Growing.", TOY).negated == ()


def test_several_motions_are_named_and_said_to_be_one_too_many():
    reading = read("A fish moving to the right and growing.", TOY)
    assert reading.motions == ("right", "growing") and reading.known
    assert reading.sentence().startswith("Understood two motions: moving to the right and growing; this prior was")
    assert "taught one motion per prompt" in reading.sentence()
    three = read("Growing, shrinking and staying still; growing.", TOY)
    assert three.motions == ("growing", "shrinking", "still")
    assert three.sentence().startswith("Understood three motions: growing, shrinking and staying still;")


def test_an_empty_prompt_gets_the_phrases_and_an_example_in_them():
    for prompt in ("", "   ", " ... !"):
        reading = read(prompt, TOY)
        assert reading.empty and not reading.known
        sentence = reading.sentence()
        assert sentence.startswith(f"This prior knows: {EVERY}. Name a subject and one of them, e.g. ")
        example = sentence.split("e.g. ", 1)[1]
        assert read(example, TOY).motions and not read(example, TOY).empty


def test_the_longer_of_two_phrases_at_the_same_word_wins():
    vocabulary = {"grow": "growing", "fast": "growing fast"}
    assert read("A tree growing fast.", vocabulary).motions == ("fast",)
    assert read("A tree growing.", vocabulary).motions == ("grow",)


def test_a_folder_declares_its_own_vocabulary(tmp_path):
    (tmp_path / "training.json").write_text(json.dumps({"vocabulary": {"hop": "hopping about"}}), encoding="utf-8")
    assert declared_vocabulary(tmp_path) == {"hop": "hopping about"}
    assert prompt_reading("A frog hopping about.", str(tmp_path)).sentence() == "Understood: hopping about."
    assert prompt_reading("A frog moving up.", tmp_path).sentence().endswith("it knows: hopping about.")
    # a rewritten declaration is read again, not the one remembered
    (tmp_path / "training.json").write_text(json.dumps({"vocabulary": {"up": "moving up"}}), encoding="utf-8")
    assert prompt_reading("A frog moving up.", tmp_path).motions == ("up",)


class _Loaded:
    """A loaded prior as animate sees it: only its name tells where it came from."""

    def __init__(self, name: str) -> None:
        self.name = name


def test_priors_without_a_declaration_say_nothing(tmp_path):
    (tmp_path / "bare").mkdir()
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "training.json").write_text(json.dumps({"steps_done": 3}), encoding="utf-8")
    for prior in ("ali-vilab/text-to-video-ms-1.7b", "Wan-AI/Wan2.1-T2V-1.3B", tmp_path / "bare", tmp_path / "other"):
        assert declared_vocabulary(prior) is None and prompt_reading("A cat galloping.", prior) is None
    assert prompt_reading("A cat moving up.", _Loaded("toy")).motions == ("up",)
    assert prompt_reading("A cat moving up.", _Loaded(str(tmp_path / "bare"))) is None


def test_the_tiny_random_checkpoint_declares_nothing(tmp_path):
    from livesketch.prior.tiny import make_tiny

    folder = make_tiny(tmp_path / "tiny")
    assert prompt_reading("A cat moving up.", folder) is None


@pytest.mark.parametrize(
    "text", ["not json", json.dumps({"vocabulary": ["moving up"]}), json.dumps({"vocabulary": {"up": "..."}})]
)
def test_a_broken_declaration_is_one_line(tmp_path, text):
    (tmp_path / "training.json").write_text(text, encoding="utf-8")
    with pytest.raises(PriorError, match="maps motion names to phrases; fix or delete it") as caught:
        declared_vocabulary(tmp_path)
    assert "\n" not in str(caught.value)


def test_reading_loads_no_model_library():
    code = (
        "import sys, livesketch.vocabulary as v; "
        "assert v.prompt_reading('A cat moving up.', 'toy').motions == ('up',); "
        "assert not {'torch', 'diffusers', 'transformers'} & set(sys.modules), sorted(sys.modules)"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
