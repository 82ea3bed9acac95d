"""The page's words about the prompt come from the chosen prior (livesketch.webapp.prompting): the
line below the prompt and prior choice, the placeholder, the examples and the empty-prompt refusal; a run
carries the same line beside its progress. Handler level; the page in chromium: test_app_browser.py."""

from __future__ import annotations

import json
from pathlib import Path

import gradio as gr
import pytest
from serving import RUN_FORM, one_stroke_svg, one_torch_thread  # noqa: F401  (the fixture: one torch thread)

from livesketch.prior.toy import vocabulary
from livesketch.vocabulary import read
from livesketch.webapp import prompting, views
from livesketch.webapp.config import TINY, TOY, AppConfig
from livesketch.webapp.forms import DEFAULT_CHOICE, RunForm
from livesketch.webapp.handlers import prompt_changed, prompt_hints, run_page
from livesketch.webapp.jobs import JobRunner
from livesketch.webapp.priors import PriorProvider
from livesketch.webapp.results import ResultStore
from livesketch.webapp.runs import FIT
from livesketch.webapp.services import Services

#: the phrases the shipped toy weights declare (the world can draw more than they were taught)
MOTIONS = vocabulary()
SETS = [DEFAULT_CHOICE, TOY]
PROMPTS = json.loads((Path(prompting.EXAMPLES) / "prompts.json").read_text(encoding="utf-8"))


@pytest.fixture
def services(tmp_path):
    config = AppConfig(prior=TINY, results_dir=tmp_path, steps=2, frames=2, size=32, device="cpu", preview_every=1)
    made = Services(
        config, JobRunner(config.queue_size), PriorProvider(tmp_path / "cache", "cpu"), ResultStore(tmp_path)
    )
    yield made
    made.runner.shutdown()


def test_the_line_under_the_prompt_says_what_the_toy_prior_understood(services):
    line, progress = prompt_changed(services, "A fish moving up.", TOY, "")
    assert line == gr.update(value=views.message("Understood: moving up."), visible=True) and progress == gr.skip()
    line = prompt_changed(services, "A horse galloping, its legs stretching.", TOY, "")[0]["value"]
    assert "This prior knows none of the phrases in the prompt; it knows: " in line and 'data-kind="error"' in line
    assert all(phrase in line for phrase in MOTIONS.values()) and "galloping" not in line
    assert "does not understand negation" in prompt_changed(services, "A fish not moving up.", TOY, "")[0]["value"]
    hidden = gr.update(value="", visible=False)
    assert prompt_changed(services, "  ", TOY, "")[0] == hidden  # an empty box: the placeholder is the example


def test_a_prior_without_a_vocabulary_and_fit_get_no_line(services):
    hidden = gr.update(value="", visible=False)
    for choice in (DEFAULT_CHOICE, FIT):  # the tiny random prior declares none; fit takes no prompt
        assert prompt_changed(services, "A horse galloping.", choice, "")[0] == hidden
        assert prompt_changed(services, "", choice, "")[0] == hidden


def test_typing_a_prompt_clears_the_empty_prompt_refusal_only(services):
    updates = list(run_page(services, RunForm(**RUN_FORM | dict(svg=one_stroke_svg(), prompt=" ", prior=TOY))))
    refusal = updates[-1][0]
    assert "The prompt is empty" in refusal
    assert prompt_changed(services, "A cat growing.", TOY, refusal)[1] == ""
    assert prompt_changed(services, "  ", TOY, refusal)[1] == gr.skip()  # still empty: it stays
    other = views.message("Queued.")
    assert prompt_changed(services, "A cat growing.", TOY, other)[1] == gr.skip()


def test_the_empty_prompt_refusal_gives_an_example_the_chosen_prior_takes(services):
    svg = one_stroke_svg()
    toy = list(run_page(services, RunForm(**RUN_FORM | dict(svg=svg, prompt="", prior=TOY))))[-1][0]
    example = toy.split("e.g. &#x27;", 1)[1].split("&#x27;", 1)[0]
    assert read(example, MOTIONS).motions  # in the toy prior's vocabulary
    default = list(run_page(services, RunForm(**RUN_FORM | dict(svg=svg, prompt="", prior=DEFAULT_CHOICE))))[-1][0]
    assert "e.g. &#x27;The cat is playing.&#x27;" in default  # the paper's prompt for its cat


def test_placeholder_and_examples_follow_the_prior_choice(services):
    placeholder, default_set, toy_set = prompt_hints(services, TOY, SETS)
    assert read(placeholder["placeholder"], MOTIONS).motions and (default_set["visible"], toy_set["visible"]) == (
        False,
        True,
    )
    placeholder, default_set, toy_set = prompt_hints(services, DEFAULT_CHOICE, SETS)
    assert placeholder["placeholder"] == "The cat is playing." and (default_set["visible"], toy_set["visible"]) == (
        True,
        False,
    )
    assert prompt_hints(services, FIT, SETS) == prompt_hints(services, DEFAULT_CHOICE, SETS)


def test_toy_examples_are_one_phrase_each_and_the_others_the_papers_kind():
    toy = prompting.example_rows(MOTIONS)
    assert len(toy) == len(PROMPTS) >= 7
    for path, prompt in toy:
        reading = read(prompt, MOTIONS)
        assert len(reading.motions) == 1 and not reading.negated, prompt
        assert prompt.startswith(f"A {Path(path).stem.replace('_', ' ')} ")
    assert len({read(p, MOTIONS).motions for _, p in toy}) >= 5  # not one motion for every sketch
    assert [p for _, p in prompting.example_rows(None)] == [PROMPTS[n] for n in sorted(PROMPTS)]
    # a vocabulary without an example's motion still gets one of its own phrases for it
    for _, prompt in prompting.example_rows({"hop": "hopping about"}):
        assert prompt.endswith(" hopping about.")


def test_a_run_with_the_toy_prior_carries_the_line_and_one_without_a_vocabulary_none(services):
    svg = one_stroke_svg()
    toy = list(run_page(services, RunForm(**RUN_FORM | dict(svg=svg, prompt="A line moving up.", prior=TOY))))
    assert "Understood: moving up." in toy[-1][0] and toy[-1][4].startswith("/a/")  # beside the finished bar
    tiny = list(run_page(services, RunForm(**RUN_FORM | dict(svg=svg, prompt="A line moving up."))))
    assert tiny[-1][4].startswith("/a/") and "Understood" not in tiny[-1][0] and "knows" not in tiny[-1][0]
