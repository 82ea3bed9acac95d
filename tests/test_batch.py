"""``livesketch batch`` without Ray: the jobs file's checks, and a half-finished job resuming.

The Ray side (tasks, retries, the web app's worker pool) is in test_ray.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from livesketch.batch import JobsFileError, load_jobs, run_batch
from livesketch.cli import main
from livesketch.optim.loop import Run
from livesketch.prior import make_tiny

EXAMPLES = Path(__file__).resolve().parents[1] / "livesketch" / "examples"
TINY_SETTINGS = {"frames": 4, "size": 32, "device": "cpu"}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    return make_tiny(tmp_path_factory.mktemp("tiny"))


def write_jobs(path: Path, lines: list) -> Path:
    path.write_text(
        "".join((line if isinstance(line, str) else json.dumps(line)) + "\n" for line in lines), encoding="utf-8"
    )
    return path


@pytest.mark.parametrize(
    "line, message",
    [
        ("{not json", "line 2 (job 1): not valid JSON"),
        ('["a list"]', "line 2 (job 1): not a JSON object"),
        ({"prompt": "p"}, 'line 2 (job 1): "sketch" must be a file path'),
        ({"sketch": "missing.svg", "prompt": "p"}, "line 2 (job 1): the sketch 'missing.svg' does not exist"),
        ({"sketch": "fish.svg"}, 'line 2 (job 1): "prompt" must be a non-empty string'),
        ({"sketch": "fish.svg", "prompt": "p", "stepz": 3}, "line 2 (job 1): unknown field 'stepz'"),
        ({"sketch": "fish.svg", "prompt": "p", "steps": 2.5}, "line 2 (job 1): steps must be a whole number"),
        ({"sketch": "fish.svg", "prompt": "p", "loop": "yes"}, "line 2 (job 1): loop must be true or false"),
        ({"sketch": "fish.svg", "prompt": "p", "motion": 3}, "line 2 (job 1): motion must be between 0 and 1"),
        ({"sketch": "fish.svg", "prompt": "p", "levels": 3}, "line 2 (job 1): unknown field 'levels'"),  # a fit's field
        ({"sketch": "fish.svg", "reference": "nope.gif"}, "line 2 (job 1): the reference 'nope.gif' does not exist"),
        ("", "line 2 (job 1): the line is empty"),
    ],
)
def test_a_bad_line_is_one_line_error_naming_it_and_exit_2(tmp_path, capsys, line, message):
    (tmp_path / "fish.svg").write_bytes((EXAMPLES / "fish.svg").read_bytes())
    jobs = write_jobs(
        tmp_path / "jobs.jsonl",
        [{"sketch": "fish.svg", "prompt": "A fish."}, line, {"sketch": "fish.svg", "prompt": "x"}],
    )
    with pytest.raises(JobsFileError) as info:
        load_jobs(jobs)
    assert str(info.value).startswith(f"{jobs} {message}")
    assert main(["batch", str(jobs), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing started


def test_fields_reach_the_config_and_a_reference_makes_a_fit(tmp_path, tiny):
    jobs = write_jobs(
        tmp_path / "jobs.jsonl",
        [
            {
                "sketch": str(EXAMPLES / "fish.svg"),
                "prompt": "A fish.",
                "prior": str(tiny),
                "steps": 7,
                "loop": True,
                "betas": [0.8, 0.9],
            },
            {
                "sketch": str(EXAMPLES / "fish.svg"),
                "reference": str(EXAMPLES / "bird.svg"),
                "levels": 2,
                "lr_local": 0.01,
            },
        ],
    )
    animate_job, fit_job = load_jobs(jobs)
    assert (animate_job.kind, animate_job.prior, animate_job.config.steps, animate_job.config.loop) == (
        "animate",
        str(tiny),
        7,
        True,
    )
    assert animate_job.config.betas == (0.8, 0.9) and type(animate_job.config).__name__ == "AnimateConfig"
    assert (fit_job.kind, fit_job.prior, fit_job.config.levels, fit_job.config.lr_local) == ("fit", None, 2, 0.01)
    assert type(fit_job.config).__name__ == "FitConfig"
    # the fingerprint follows the inputs' bytes and every setting
    again = load_jobs(jobs)[0]
    assert again.fingerprint() == animate_job.fingerprint() != fit_job.fingerprint()
    copy = tmp_path / "fish.svg"
    copy.write_bytes((EXAMPLES / "fish.svg").read_bytes() + b"\n")
    write_jobs(
        jobs,
        [{"sketch": str(copy), "prompt": "A fish.", "prior": str(tiny), "steps": 7, "loop": True, "betas": [0.8, 0.9]}],
    )
    assert load_jobs(jobs)[0].fingerprint() != animate_job.fingerprint()

    # a toy-prior job starts from the toy prior's recommended settings; the job's own fields win
    from livesketch.prior.recommended import recommended

    write_jobs(
        jobs, [{"sketch": str(EXAMPLES / "fish.svg"), "prompt": "A fish moving up.", "prior": "toy", "steps": 7}]
    )
    config, own = load_jobs(jobs)[0].config, recommended("toy")["animate"]
    assert config.steps == 7 and all(getattr(config, k) == v for k, v in own.items() if k != "steps")


def test_an_interrupted_job_resumes_from_its_checkpoint_and_a_finished_one_is_never_rewritten(
    tmp_path, tiny, monkeypatch
):
    torch.set_num_threads(1)
    line = {
        "sketch": str(EXAMPLES / "fish.svg"),
        "prompt": "A fish.",
        "prior": str(tiny),
        "steps": 4,
        "checkpoint_every": 2,
        **TINY_SETTINGS,
    }
    jobs = load_jobs(write_jobs(tmp_path / "jobs.jsonl", [line]))
    out = tmp_path / "out"
    step = Run.step

    def crash_at_step_3(self, i):
        if i == 3:
            raise KeyboardInterrupt  # Ctrl-C, or a killed process: after the checkpoint at step 2
        return step(self, i)

    monkeypatch.setattr(Run, "step", crash_at_step_3)
    with pytest.raises(KeyboardInterrupt):
        run_batch(jobs, out)
    assert not (out / "0").exists() and (out / ".partial" / "0" / "checkpoint.pt").is_file()
    monkeypatch.setattr(Run, "step", step)
    (record,) = run_batch(jobs, out)
    assert record["status"] == "done" and record["error"] is None and "0/animation.svg" in record["outputs"]
    run = json.loads((out / "0" / "run.json").read_text())
    assert run["resumed_from"] == 2 and run["steps_done"] == 4 and len(run["loss"]["local"]) == 4
    assert not (out / ".partial" / "0").exists()
    summary = [json.loads(s) for s in (out / "summary.jsonl").read_text().splitlines()]
    assert summary == [record]

    # other settings for the same job index: the finished folder is kept as it is, the job fails
    before = {p: p.stat().st_mtime_ns for p in (out / "0").rglob("*")}
    changed = load_jobs(write_jobs(tmp_path / "jobs.jsonl", [{**line, "seed": 7}]))
    (failed,) = run_batch(changed, out)
    assert failed["status"] == "failed" and "holds results of other inputs or settings" in failed["error"]
    assert {p: p.stat().st_mtime_ns for p in (out / "0").rglob("*")} == before
