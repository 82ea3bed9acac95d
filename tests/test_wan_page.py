"""The page offers the Wan 2.1 prior beside the configured one, unavailable without a GPU as
ModelScope is; choosing it (on the page, in a batch job, on the command line) applies the Wan
family's recommended settings."""

from __future__ import annotations

import json

import pytest
from conftest import EXAMPLES

from livesketch.batch import load_jobs
from livesketch.optim.config import AnimateConfig
from livesketch.prior.checkpoint import DEFAULT_PRIOR
from livesketch.prior.family import WAN_PRIOR
from livesketch.prior.recommended import family_settings
from livesketch.webapp.config import TOY, WAN, AppConfig
from livesketch.webapp.forms import DEFAULT_CHOICE, FormError, RunForm, choice_prior, prior_choices
from livesketch.webapp.handlers import prior_settings
from livesketch.webapp.jobs import JobRunner
from livesketch.webapp.priors import PriorProvider
from livesketch.webapp.results import ResultStore
from livesketch.webapp.runs import FIT
from livesketch.webapp.services import Services

NO_GPU = "unavailable: this server has no GPU"


def services_for(tmp_path, **config) -> Services:
    app = AppConfig(results_dir=tmp_path, **config)
    return Services(app, JobRunner(app.queue_size), PriorProvider(tmp_path / "cache", "cpu"), ResultStore(tmp_path))


def test_wan_is_offered_beside_modelscope_and_unavailable_without_a_gpu(tmp_path):
    services = services_for(tmp_path, prior=DEFAULT_PRIOR, device="cpu")
    labels = {value: label for label, value in prior_choices(services.config)}
    assert list(labels) == [DEFAULT_CHOICE, WAN, TOY, FIT]
    assert WAN_PRIOR in labels[WAN] and NO_GPU in labels[WAN]
    assert NO_GPU in labels[DEFAULT_CHOICE]  # as ModelScope is
    assert choice_prior(services.config, WAN) == WAN_PRIOR
    form = RunForm("<svg/>", "a cat dancing", WAN, None, 0.5, 1.0, 0.01, 0.05, 0.1, 10, 17, 8.0, 7, False)
    with pytest.raises(FormError, match="unavailable: this server has no GPU"):
        form.prior_name(services.config)
    on_gpu = services_for(tmp_path / "gpu", prior=DEFAULT_PRIOR, device="cuda")
    labels = {value: label for label, value in prior_choices(on_gpu.config)}
    assert NO_GPU not in labels[WAN] and NO_GPU not in labels[DEFAULT_CHOICE]
    configured = services_for(tmp_path / "wan", prior=WAN_PRIOR, device="cpu")
    assert [value for _, value in prior_choices(configured.config)] == [DEFAULT_CHOICE, TOY, FIT]
    for s in (services, on_gpu, configured):
        s.runner.shutdown()


def test_choosing_wan_applies_its_recommended_settings(tmp_path):
    own = family_settings("wan")["animate"]
    assert own["recipe"] == "fast" and own["frames"] == 17
    services = services_for(tmp_path, prior=DEFAULT_PRIOR, device="cuda", steps=500, frames=24)
    _, steps, frames, *_ = prior_settings(services, WAN)
    assert (steps, frames) == (own["steps"], own["frames"])
    _, steps, frames, *_ = prior_settings(services, DEFAULT_CHOICE)
    assert (steps, frames) == (500, 24)
    services.runner.shutdown()
    config = AnimateConfig.for_prior(WAN_PRIOR, seed=3)  # what the CLI and the page build
    assert (config.recipe, config.frames, config.steps, config.seed) == ("fast", 17, own["steps"], 3)

    class Loaded:  # a loaded Wan prior under a name the settings know nothing of
        family, name = "wan", "someone/wan-copy"

    assert AnimateConfig.for_prior(Loaded()).recipe == "fast"
    jobs = tmp_path / "jobs.jsonl"
    job = {"sketch": str(EXAMPLES / "fish.svg"), "prompt": "A fish swimming.", "prior": WAN_PRIOR, "steps": 9}
    jobs.write_text(json.dumps(job) + "\n")
    batch = load_jobs(jobs)[0].config
    assert (batch.recipe, batch.frames, batch.steps) == ("fast", 17, 9)  # the job's own field wins
