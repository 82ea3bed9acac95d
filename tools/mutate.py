"""Mutation check: inject named bugs into a temporary copy of the repository and see whether the
tests that should catch each one fail.

    python tools/mutate.py                 # every mutation; prints a killed / survived table
    python tools/mutate.py --list          # the mutations, without running anything
    python tools/mutate.py --only vae-input-range sds-sign-flip

The copy has no ``../shared`` next to it, so this is what a bare clone of the project catches.
Before the mutants, the union of their test selections runs once on the unmutated copy: a test
that fails without a bug proves nothing when it fails with one. A mutation whose original snippet
no longer occurs exactly once in its file is reported ``stale`` (update the table; the code moved).
Exit status: 0 when every mutant was killed, 1 when one survived, 2 when the check itself broke.
Standard library only; run it before resolving issues that touch the core, and keep the table
growing with every bug a review finds.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutation:
    """One injected bug: in ``file``, each ``(original, replacement)`` pair is swapped once."""

    name: str
    file: str
    edits: tuple[tuple[str, str], ...]
    tests: tuple[str, ...]
    what: str


#: the end-to-end check that the toy prior moves sketches the way the prompt says
FOLLOW = "tests/test_toy_prior.py::test_the_prompt_drives_the_motion_end_to_end"
#: the API fuzz tests, and its table of the values an attack run reported
API = "tests/test_harden_api.py::"
API_REPORTED = API + "test_the_reported_values_are_refused_in_one_line"
#: cairo parity of self-overlapping and even-odd fills
FILL_RULE = "tests/test_raster_fill_rule.py::"
#: the page's progress: a bar from step 1, its time left, the stall notice, the queue position
PROGRESS = "tests/test_app_progress.py::"
#: the page's downloads and signals, without and with a browser
PAGE_DOWNLOADS = "tests/test_page_downloads.py::"
PAGE_FEEDBACK = "tests/test_app_feedback.py::"
#: the prompt read against a prior's declared vocabulary, and the page's words about it
PROMPT = "tests/test_prompt_vocabulary.py::"
PAGE_PROMPT = "tests/test_app_prompt_reading.py::"
#: the fifteen motion classes on analytic clips
MOTION_CLASSES = "tests/test_motion_classes.py::"

MUTATIONS = (
    Mutation(
        "vae-input-range",
        "livesketch/prior/diffusers_prior.py",
        (
            (
                "fit_frames(frames.to(self.device), self.resolution) * 2.0 - 1.0",
                "fit_frames(frames.to(self.device), self.resolution)",
            ),
        ),
        ("tests/test_prior_inputs.py::test_the_vae_encodes_frames_mapped_to_minus_one_one",),
        "the VAE gets frames in [0, 1] instead of 2x - 1",
    ),
    Mutation(
        "unet-zero-text",
        "livesketch/prior/sds.py",
        (
            (
                "embeddings = torch.cat([prompt.uncond.expand(batch, -1, -1), prompt.cond.expand(batch, -1, -1)])",
                "embeddings = torch.zeros_like(\n"
                "torch.cat([prompt.uncond.expand(batch, -1, -1), prompt.cond.expand(batch, -1, -1)]))",
            ),
        ),
        ("tests/test_prior_inputs.py::test_the_unet_gets_the_prompts_text_embedding",),
        "the UNet gets zeroed text embeddings",
    ),
    Mutation(
        "unet-timestep-zero",
        "livesketch/prior/sds.py",
        (
            (
                "torch.cat([noisy, noisy]), timestep.expand(2 * batch)",
                "torch.cat([noisy, noisy]), torch.zeros_like(timestep).expand(2 * batch)",
            ),
        ),
        ("tests/test_prior_inputs.py::test_the_unet_gets_the_drawn_timestep_and_the_matching_noisy_latents",),
        "the UNet gets timestep 0 whatever was drawn",
    ),
    Mutation(
        "augment-off-api",
        "livesketch/optim/animate.py",
        (("            augment=config.augment,\n", "            augment=False,\n"),),
        ("tests/test_loop_inputs.py::test_the_api_scores_warped_frames_by_default_and_plain_ones_when_asked",),
        "animate() never warps the frames it scores",
    ),
    Mutation(
        "augment-off-loop",
        "livesketch/optim/loop.py",
        (("            if p.augment:\n", "            if False:\n"),),
        ("tests/test_loop_inputs.py::test_the_api_scores_warped_frames_by_default_and_plain_ones_when_asked",),
        "the loop skips the warp of augmenting passes",
    ),
    Mutation(
        "augment-off-cli",
        "livesketch/cli/animate.py",
        (("augment=not args.no_augment", "augment=False"),),
        ("tests/test_loop_inputs.py::test_the_cli_scores_warped_frames",),
        "livesketch animate never warps",
    ),
    Mutation(
        "open-fill-closing-edge",
        "livesketch/raster/rasterizer.py",
        (
            ("parts[0] += [a[filled], pts[:, layout.closing[:, 1]].reshape(-1, 2)]", "parts[0] += [a[filled]]"),
            ("parts[1] += [b[filled], pts[:, layout.closing[:, 0]].reshape(-1, 2)]", "parts[1] += [b[filled]]"),
            ("parts[2] += [frame[filled], fr.repeat_interleave(len(layout.closing))]", "parts[2] += [frame[filled]]"),
            (
                "parts[3] += [2 * stroke[filled], (2 * layout.closing_stroke).repeat(frames)]",
                "parts[3] += [2 * stroke[filled]]",
            ),
        ),
        ("tests/test_raster_fidelity.py::test_open_filled_stroke_with_a_tilted_closing_edge_matches_cairo",),
        "an open filled path loses its implicit closing edge",
    ),
    Mutation(
        "share-no-referrer-policy",
        "livesketch/webapp/share.py",
        (('    "Referrer-Policy": "no-referrer",\n', ""),),
        ("tests/test_share_route.py::test_a_share_link_answers_with_exactly_the_locked_down_headers",),
        "share links send no Referrer-Policy",
    ),
    Mutation(
        "share-no-cache-control",
        "livesketch/webapp/share.py",
        (
            (
                'SVG_HEADERS = {**LOCKED_DOWN, "Cache-Control": "public, max-age=31536000, immutable"}',
                "SVG_HEADERS = {**LOCKED_DOWN}",
            ),
        ),
        ("tests/test_share_route.py::test_a_share_link_answers_with_exactly_the_locked_down_headers",),
        "share links send no Cache-Control",
    ),
    Mutation(
        "share-404-sniffable",
        "livesketch/webapp/share.py",
        (('status_code=404, headers={"X-Content-Type-Options": "nosniff"})', "status_code=404)"),),
        ("tests/test_share_route.py::test_unknown_links_404_with_nosniff_and_nothing_else",),
        "the share route's 404 lacks nosniff",
    ),
    Mutation(
        "ids-16-bits",
        "livesketch/webapp/results.py",
        (("return secrets.token_urlsafe(ID_BYTES)", 'return secrets.token_urlsafe(2) + "A" * 19'),),
        ("tests/test_share_route.py::test_ids_carry_128_random_bits",),
        "result ids carry 16 random bits (still 22 characters)",
    ),
    Mutation(
        "share-router-after-mount",
        "livesketch/webapp/server.py",
        (
            ('    app.include_router(share_router(services.store))  # before the mount: "/" would catch /a/...\n', ""),
            (
                "    return app, services",
                "    app.include_router(share_router(services.store))\n    return app, services",
            ),
        ),
        ("tests/test_share_route.py::test_a_share_link_answers_with_exactly_the_locked_down_headers",),
        "the share router is mounted after Gradio's '/' (links 404)",
    ),
    Mutation(
        "fit-coarse-weight-constant",
        "livesketch/optim/fit.py",
        (("config.levels, (1.0 - step / config.steps) ** 2)", "config.levels, 1.0)"),),
        ("tests/test_loop_inputs.py::test_fit_decays_the_coarse_levels_to_nothing",),
        "fit's coarse pyramid levels never fade",
    ),
    Mutation(
        "prior-seed-ignored",
        "livesketch/optim/animate.py",
        (
            (
                '"prior": torch.Generator(device=prior_device).manual_seed(config.seed + 2)',
                '"prior": torch.Generator(device=prior_device).manual_seed(2)',
            ),
        ),
        ("tests/test_loop_inputs.py::test_the_priors_noise_follows_the_seed",),
        "the prior's noise ignores --seed",
    ),
    # The whole chain with the trained toy prior: each of these passes every unit test of its stage
    # that it does not target, and must fail the end-to-end prompt-following check.
    Mutation(
        "follow-guidance-halves-swap",
        "livesketch/prior/sds.py",
        (("noise_uncond, noise_cond = predict_both(", "noise_cond, noise_uncond = predict_both("),),
        (FOLLOW,),
        "classifier-free guidance with the halves swapped, seen end to end",
    ),
    Mutation(
        "follow-sds-sign-flip",
        "livesketch/prior/sds.py",
        (("* (noise_pred - noise)", "* (noise - noise_pred)"),),
        (FOLLOW,),
        "the SDS gradient points away from the data, seen end to end",
    ),
    Mutation(
        "follow-frames-channels-transposed",
        "livesketch/prior/diffusers_prior.py",
        (
            (
                "return latents.permute(1, 0, 2, 3).unsqueeze(0)",
                "return latents.reshape(latents.shape[1], latents.shape[0], *latents.shape[2:]).unsqueeze(0)",
            ),
        ),
        (FOLLOW,),
        "the UNet gets frames and channels mixed up (a reshape where a permute belongs)",
    ),
    Mutation(
        "follow-text-dropped",
        "livesketch/prior/sds.py",
        (("prompt.cond.expand(batch, -1, -1)])", "prompt.uncond.expand(batch, -1, -1)])"),),
        (FOLLOW,),
        "the prompt's text embedding never reaches the UNet (the empty prompt's in its place)",
    ),
    Mutation(
        "sds-sign-flip",
        "livesketch/prior/sds.py",
        (("* (noise_pred - noise)", "* (noise - noise_pred)"),),
        ("tests/test_prior_sds.py",),
        "control: the SDS gradient points away from the data",
    ),
    Mutation(
        "guidance-halves-swap",
        "livesketch/prior/sds.py",
        (("noise_uncond, noise_cond = predict_both(", "noise_cond, noise_uncond = predict_both("),),
        ("tests/test_prior_sds.py",),
        "control: classifier-free guidance with the halves swapped",
    ),
    Mutation(
        "resume-drops-generators",
        "livesketch/optim/loop.py",
        (("            self.generators[name].set_state(gen_state)\n", "            pass\n"),),
        ("tests/test_animator.py::test_resume_after_interruption_equals_an_uninterrupted_run",),
        "control (survived in a bare clone before): resume restarts the random streams",
    ),
    Mutation(
        "fit-local-path-frozen",
        "livesketch/optim/fit.py",
        (
            (
                'field_groups(field_, config.lr_local, config.lr_global)["joint"]',
                'field_groups(field_, config.lr_local, config.lr_global)["global"]',
            ),
        ),
        ("tests/test_fit.py::test_the_local_path_is_needed_for_the_wiggle",),
        "control (survived in a bare clone before): fit steps only the global path",
    ),
    # hardening, second round: files outside OUT, bounded input (batch, eval)
    Mutation(
        "batch-partial-link-followed",
        "livesketch/files.py",
        (
            (
                "    if path.is_symlink():\n        path.unlink()\n    path.mkdir(exist_ok=True)",
                "    path.mkdir(exist_ok=True)",
            ),
        ),
        ("tests/test_harden_batch.py::test_a_linked_partial_folder_is_replaced_and_what_it_points_at_is_kept",),
        "a link at OUT/.partial is kept and followed: a stale job folder behind it is deleted outside OUT",
    ),
    Mutation(
        "batch-partial-inner-link-kept",
        "livesketch/batch/execute.py",
        (("if any(os.path.islink(os.path.join(folder, name)) for name in dirs + names):", "if False:"),),
        ("tests/test_harden_batch.py::test_a_linked_or_link_holding_partial_job_folder_is_never_followed",),
        "a partial folder holding a link is resumed: the job writes through the link",
    ),
    Mutation(
        "batch-read-through-folder-link",
        "livesketch/files.py",
        (("        if current.is_symlink():\n            return True", "        if False:\n            return True"),),
        ("tests/test_harden_batch.py::test_a_linked_job_folder_fails_that_job_and_is_never_read",),
        "OUT/<i>/job.json is read through a linked job folder: a job is skipped on a file outside OUT",
    ),
    Mutation(
        "batch-job-folder-link-accepted",
        "livesketch/batch/execute.py",
        (("    if final.is_symlink():\n        return record(", "    if False:\n        return record("),),
        ("tests/test_harden_batch.py::test_a_linked_job_folder_fails_that_job_and_is_never_read",),
        "a link at OUT/<i> is not named as such (the job fails for the wrong reason)",
    ),
    Mutation(
        "write-through-temporary-link",
        "livesketch/files.py",
        (
            ("    tmp.unlink(missing_ok=True)  # a link or a leftover there goes; what a link points at stays\n", ""),
            (
                "os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | _CLOEXEC",
                "os.O_WRONLY | os.O_CREAT | os.O_TRUNC | _CLOEXEC",
            ),
        ),
        (
            "tests/test_harden_batch.py::test_linked_reports_and_temporary_files_are_replaced_not_written_through",
            "tests/test_harden_eval.py::test_plot_replaces_links_and_never_writes_through_them",
            "tests/test_harden_eval.py::test_the_suite_replaces_linked_results_files",
        ),
        "the temporary file is opened through a link at its name: summary, gallery, pictures, results written outside",
    ),
    Mutation(
        "batch-sketch-any-file",
        "livesketch/batch/jobs.py",
        (
            (
                '        check_regular(path, MAX_SKETCH_BYTES if key == "sketch" else MAX_REFERENCE_BYTES)',
                "        pass",
            ),
        ),
        (
            "tests/test_harden_batch.py::test_a_sketch_that_is_not_a_small_regular_file_is_refused_before_anything_reads_it",
        ),
        "a sketch of /dev/zero, /, a FIFO or 3 GB is accepted (then read without end at run time)",
    ),
    Mutation(
        "batch-jobs-file-uncapped",
        "livesketch/batch/jobs.py",
        (("read_capped(path, MAX_JOBS_BYTES)", "read_capped(path, 2**40)"),),
        ("tests/test_harden_batch.py::test_a_jobs_file_that_is_not_a_small_regular_file_is_one_line",),
        "the jobs file's size cap is ignored: a 3 GB jobs file is read whole",
    ),
    Mutation(
        "batch-deep-json-uncaught",
        "livesketch/batch/jobs.py",
        (
            (
                '    except RecursionError:\n        raise JobsFileError("not valid JSON (nested',
                '    except ZeroDivisionError:\n        raise JobsFileError("not valid JSON (nested',
            ),
        ),
        ("tests/test_harden_batch.py::test_hostile_jobs_lines_are_one_line_errors",),
        "a jobs line nested 200k deep escapes as a RecursionError traceback",
    ),
    Mutation(
        "batch-long-number-uncaught",
        "livesketch/batch/jobs.py",
        (
            (
                "    except ValueError:  # an integer of more digits than Python converts",
                "    except ZeroDivisionError:",
            ),
        ),
        ("tests/test_harden_batch.py::test_hostile_jobs_lines_are_one_line_errors",),
        "a 5,000-digit number in a jobs line escapes as a ValueError traceback",
    ),
    Mutation(
        "batch-float-overflow",
        "livesketch/batch/jobs.py",
        (
            (
                "    try:\n        number = float(value)\n    except OverflowError:\n        return None\n",
                "    number = float(value)\n",
            ),
        ),
        ("tests/test_harden_batch.py::test_hostile_jobs_lines_are_one_line_errors",),
        "a 400-digit number for a float setting escapes as an OverflowError traceback",
    ),
    Mutation(
        "batch-out-file-unchecked",
        "livesketch/batch/run.py",
        (
            (
                "    out = Path(out).resolve()\n    if out.exists() and not out.is_dir():",
                "    out = Path(out).resolve()\n    out.mkdir(parents=True, exist_ok=True)\n"
                "    if out.exists() and not out.is_dir():",
            ),
        ),
        ("tests/test_harden_batch.py::test_an_output_folder_that_cannot_be_one_is_a_one_line_error",),
        "-o a regular file or /proc/version: a FileExistsError traceback",
    ),
    Mutation(
        "ray-address-not-probed",
        "livesketch/batch/cluster.py",
        (("    target = host_port(address)\n", "    target = None\n"),),
        ("tests/test_harden_batch.py::test_a_ray_address_where_nothing_listens_fails_fast_in_one_line",),
        "--ray 127.0.0.1:1 waits for Ray's own retries (minutes) instead of failing at once",
    ),
    Mutation(
        "reference-frames-uncapped",
        "livesketch/batch/jobs.py",
        (
            (
                "            hash_capped(h, file, max_bytes)\n",
                "            h.update(file.read_bytes()) if file.is_file() else None\n",
            ),
        ),
        (
            "tests/test_harden_batch.py::test_a_reference_folder_is_hashed_frame_by_frame_with_a_cap_and_regular_files_only",
        ),
        "a reference folder's frames are read whole, without a cap",
    ),
    Mutation(
        "suite-sketch-outside",
        "livesketch/metrics/suite.py",
        (("    if path is None or not path.is_relative_to(root) or path == root:", "    if path is None:"),),
        ("tests/test_harden_eval.py::test_the_suite_refuses_a_sketch_outside_its_folder",),
        "prompts.json naming ../, an absolute path or a link out animates a file outside the suite's folder",
    ),
    Mutation(
        "suite-results-links-followed",
        "livesketch/metrics/suite.py",
        (("        _refuse_links(folder)\n", ""),),
        ("tests/test_harden_eval.py::test_a_link_in_a_sketchs_results_stops_the_suite_in_one_line",),
        "a link at OUT/<name> or in it is followed: the suite reads or writes outside OUT",
    ),
    Mutation(
        "plot-through-link",
        "livesketch/metrics/pictures.py",
        (
            (
                '    write_replacing(written["motion"], motion_chart_svg(animation.frames, losses))',
                '    written["motion"].write_text(motion_chart_svg(animation.frames, losses))',
            ),
        ),
        ("tests/test_harden_eval.py::test_plot_replaces_links_and_never_writes_through_them",),
        "eval --plot writes motion.svg through a link to a file outside",
    ),
    Mutation(
        "run-json-uncapped",
        "livesketch/metrics/runs.py",
        (("read_capped(path, MAX_RUN_JSON_BYTES)", "read_capped(path, 2**40)"),),
        ("tests/test_harden_eval.py::test_a_3_gb_run_json_is_refused_without_reading_it",),
        "a 3 GB run.json is read whole",
    ),
    Mutation(
        "run-json-deep-uncaught",
        "livesketch/metrics/runs.py",
        (
            (
                "    except (ValueError, RecursionError):  # not UTF-8, not JSON, nested too deeply, a number too long",
                "    except (UnicodeDecodeError, json.JSONDecodeError):",
            ),
        ),
        ("tests/test_harden_eval.py::test_a_hostile_run_json_is_one_line",),
        "run.json nested 100k deep or with a 5,000-digit number escapes as a traceback",
    ),
    Mutation(
        "run-json-loss-overflow",
        "livesketch/metrics/runs.py",
        (
            (
                "    try:\n        return math.isfinite(value)\n    except OverflowError:\n        return False",
                "    return math.isfinite(value)",
            ),
        ),
        ("tests/test_harden_eval.py::test_a_loss_curve_no_float_holds_is_left_out",),
        "a 400-digit loss value escapes as an OverflowError traceback",
    ),
    # hardening, second round: the web server
    Mutation(
        "record-field-types-unchecked",
        "livesketch/webapp/records.py",
        (("    return isinstance(value, _TYPES[name])", "    return True"),),
        ("tests/test_harden_server.py::test_damaged_run_records_are_set_aside_once_and_shown_failed",),
        "a status of mixed types is taken",
    ),
    Mutation(
        "record-deep-nesting",
        "livesketch/webapp/records.py",
        (
            (
                "    except RecursionError:\n        raise ValueError",
                "    except ZeroDivisionError:\n        raise ValueError",
            ),
        ),
        (
            "tests/test_harden_server.py::test_damaged_run_records_are_set_aside_once_and_shown_failed",
            "tests/test_harden_server.py::test_a_damaged_request_fails_its_resume_instead_of_the_start_up",
        ),
        "json's RecursionError escapes",
    ),
    Mutation(
        "step-times-unchecked",
        "livesketch/webapp/capacity.py",
        (
            (
                "        self._table: dict[str, list[float]] = read_table(self.path)",
                '        self._table = json.loads(self.path.read_text(encoding="utf-8")) if self.path.is_file() '
                "else {}",
            ),
        ),
        ("tests/test_harden_server.py::test_damaged_step_times_are_ignored_in_one_line_and_the_run_is_recorded",),
        "step_times.json read unchecked",
    ),
    Mutation(
        "follower-dies",
        "livesketch/webapp/tracking.py",
        (
            (
                '        except Exception:\n            log.exception("writing the record',
                '        except OSError:\n            log.exception("writing the record',
            ),
        ),
        ("tests/test_harden_server.py::test_the_follower_outlives_an_event_it_cannot_record",),
        "the follower thread dies on an event it cannot record",
    ),
    Mutation(
        "measured-before-done",
        "livesketch/webapp/tracking.py",
        (
            (
                "        try:  # before the record turns final, so the page's next estimate has it; never instead "
                "of it\n            _measured(services, run_id, info)\n        except Exception:\n"
                '            log.exception("storing the step times of run %s failed", run_id)\n',
                "        _measured(services, run_id, info)\n",
            ),
        ),
        ("tests/test_harden_server.py::test_the_follower_outlives_an_event_it_cannot_record",),
        "a failed measurement keeps the run from turning done",
    ),
    Mutation(
        "long-query-kept",
        "livesketch/webapp/guard.py",
        (("    if len(query) <= MAX_QUERY_BYTES:\n        return scope", "    if True:\n        return scope"),),
        (
            "tests/test_harden_server.py::test_an_overlong_run_id_is_answered_as_an_unknown_run",
            "tests/test_harden_server.py::test_the_query_a_long_run_id_leaves_for_the_app",
        ),
        "a 100k query reaches Gradio",
    ),
    Mutation(
        "long-head-kept",
        "livesketch/webapp/guard.py",
        (("        if _head_bytes(scope) > MAX_HEAD_BYTES:", "        if False:"),),
        ("tests/test_harden_server.py::test_an_overlong_run_id_is_answered_as_an_unknown_run",),
        "a 70k Host header reaches Gradio",
    ),
    Mutation(
        "file-route-exact",
        "livesketch/webapp/guard.py",
        (
            (
                '        if FILE_ROUTE.search(re.sub(r"/{2,}", "/", scope["path"])):',
                '        if "/gradio_api/file=" in scope["path"]:',
            ),
        ),
        ("tests/test_harden_server.py::test_every_file_route_gets_the_locked_down_headers",),
        "file// served without the locked-down headers",
    ),
    Mutation(
        "body-rate-ignored",
        "livesketch/webapp/guard.py",
        (
            (
                "        wait = min(self.idle_s, self.opened + self.idle_s + "
                "self.received / MIN_BODY_RATE - time.monotonic())",
                "        wait = self.idle_s",
            ),
        ),
        ("tests/test_harden_server.py::test_trickling_heads_and_bodies_are_cut_off",),
        "a body trickling 1 byte per 0.2 s stays open",
    ),
    Mutation(
        "stream-deadline",
        "livesketch/webapp/guard.py",
        (
            (
                "        if self.done:  # the app waits for the client to go (a stream): no deadline\n         "
                "   return await self._receive()\n",
                "",
            ),
        ),
        ("tests/test_harden_server.py::test_trickling_heads_and_bodies_are_cut_off",),
        "event streams are cut at the body deadline",
    ),
    Mutation(
        "head-deadline-off",
        "livesketch/webapp/launch.py",
        (
            (
                "            self._head_timer = self.loop.call_later(head_s, self._head_late)",
                "            self._head_timer = self.loop.call_later(3600, self._head_late)",
            ),
        ),
        ("tests/test_harden_server.py::test_trickling_heads_and_bodies_are_cut_off",),
        "silent and trickling heads stay open",
    ),
    Mutation(
        "plain-h11",
        "livesketch/webapp/launch.py",
        (("        http=_timed_protocol(config.request_timeout_s),", '        http="h11",'),),
        ("tests/test_harden_server.py::test_the_server_is_run_with_the_head_deadline",),
        "the server runs uvicorn's h11 without the head deadline",
    ),
    Mutation(
        "folder-reference",
        "livesketch/webapp/forms.py",
        (
            (
                "        if not stat.S_ISREG(info.st_mode):\n            raise FormError(NOT_A_FILE)",
                "        if False:\n            raise FormError(NOT_A_FILE)",
            ),
        ),
        (
            "tests/test_harden_server.py::test_a_folder_under_the_uploads_is_refused_as_a_reference_and_never_kept",
            "tests/test_harden_server.py::test_a_fifo_named_as_an_upload_is_refused_without_a_hang",
        ),
        "a folder passes as the fit reference",
    ),
    Mutation(
        "folder-kept-by-gradio",
        "livesketch/webapp/ui.py",
        (("        return path is None or is_http_url_like(str(path)) or regular_file(path)", "        return True"),),
        ("tests/test_harden_server.py::test_a_folder_under_the_uploads_is_refused_as_a_reference_and_never_kept",),
        "a folder is kept among Gradio's files",
    ),
    Mutation(
        "reference-box-folder",
        "livesketch/webapp/handlers.py",
        (
            (
                "    if not regular_file(path):  # a folder under the upload folder would be read as PNG frames",
                "    if False:",
            ),
        ),
        (
            "tests/test_harden_server.py::test_a_folder_under_the_uploads_is_refused_as_a_reference_and_never_kept",
            "tests/test_harden_server.py::test_a_fifo_named_as_an_upload_is_refused_without_a_hang",
        ),
        "the reference box reads a folder",
    ),
    Mutation(
        "upload-fifo",
        "livesketch/webapp/handlers.py",
        (
            (
                "    if not regular_file(path):  # expired, or a path the client named that is no uploaded file",
                "    if False:",
            ),
        ),
        ("tests/test_harden_server.py::test_a_fifo_named_as_an_upload_is_refused_without_a_hang",),
        "an SVG upload path naming a FIFO hangs the handler",
    ),
    Mutation(
        "budget-walk",
        "livesketch/svg/load.py",
        (("        self.deadline.check()\n        name = _name(element)", "        name = _name(element)"),),
        ("tests/test_harden_server.py::test_the_parse_budget_refuses_a_costly_file_in_one_line",),
        "the walk ignores the budget",
    ),
    Mutation(
        "budget-clip",
        "livesketch/svg/load.py",
        (
            (
                "        if deadline is not None:\n            deadline.check()",
                "        if False:\n            deadline.check()",
            ),
        ),
        ("tests/test_harden_server.py::test_the_parse_budget_refuses_a_costly_file_in_one_line",),
        "the edge cut ignores the budget",
    ),
    Mutation(
        "run-without-budget",
        "livesketch/webapp/handlers.py",
        (
            (
                "        sketch = sketch_from_editor(form.svg, config.max_upload_bytes, config.parse_budget_s, load)",
                "        sketch = sketch_from_editor(form.svg, config.max_upload_bytes, None, load)",
            ),
        ),
        ("tests/test_harden_server.py::test_the_run_form_parses_within_the_servers_budget",),
        "Run parses without the server's budget",
    ),
    Mutation(
        "no-visitor-line",
        "livesketch/webapp/parsing.py",
        (("        if visitor is None:\n            return None", "        if True:\n            return None"),),
        ("tests/test_harden_server.py::test_one_visitors_heavy_parses_wait_in_their_own_line_not_in_anothers_way",),
        "one visitor's parses take every shared place",
    ),
    Mutation(
        "parse-in-the-servers-process",
        "livesketch/webapp/parsing.py",
        (
            (
                "                    yield self.workers.load\n",
                '                    yield __import__("livesketch").load_svg\n',
            ),
        ),
        ("tests/test_harden_server.py::test_parses_run_in_a_worker_process_not_the_servers",),
        "SVGs are parsed in the server's own process, holding its interpreter",
    ),
    Mutation(
        "overrunning-worker-kept",
        "livesketch/webapp/parsing.py",
        (
            (
                "            if budget_s is not None and not self._conn.poll(budget_s + GRACE_S):",
                "            if False:",
            ),
        ),
        ("tests/test_harden_server.py::test_a_worker_past_its_budget_is_stopped_and_replaced",),
        "a worker past its file's budget is waited for instead of stopped",
    ),
    Mutation(
        "worker-memory-uncapped",
        "livesketch/webapp/parsing.py",
        (("    _cap_memory(memory_bytes)\n", "    pass\n"),),
        ("tests/test_harden_server.py::test_a_file_past_a_workers_memory_is_refused_in_one_line",),
        "a parse worker may take any memory",
    ),
    Mutation(
        "parse-before-share",
        "livesketch/webapp/handlers.py",
        (("    services.runner.check_room(who)  # nor does a run the queue would refuse\n", ""),),
        ("tests/test_harden_server.py::test_a_visitor_whose_share_is_full_costs_no_parse",),
        "a visitor whose share is full still costs a parse",
    ),
    # hardening, second round: the editor keeps line styles
    Mutation(
        "editor-payload-drops-line-styles",
        "livesketch/webapp/sketches.py",
        (("**_line_style(sketch, s),", ""),),
        (
            "tests/test_editor_styles.py::test_the_payload_sends_line_styles_as_keywords_and_numbers",
            "tests/test_editor_styles.py::test_an_uploaded_sketchs_line_styles_survive_the_editor_and_the_run",
        ),
        "the server sends the editor no caps, joins, dashes or fill rules",
    ),
    Mutation(
        "editor-payload-keyword-unchecked",
        "livesketch/webapp/sketches.py",
        (
            ("isinstance(value, str) and value in allowed and value != default", "value != default"),
            ("style[key] = allowed[allowed.index(value)]", "style[key] = str(value)"),
        ),
        ("tests/test_editor_styles.py::test_hostile_line_styles_never_reach_the_payload",),
        "a sketch's cap/join/fill-rule text is echoed into the page",
    ),
    Mutation(
        "editor-payload-nonfinite",
        "livesketch/webapp/sketches.py",
        (("return round(number, 9) if math.isfinite(number) else None", "return round(number, 9)"),),
        ("tests/test_editor_styles.py::test_hostile_line_styles_never_reach_the_payload",),
        "NaN/Infinity dash lengths reach the payload",
    ),
    Mutation(
        "editor-payload-miter-below-one",
        "livesketch/webapp/sketches.py",
        (("limit is not None and limit >= 1 and limit != 4", "limit is not None and limit != 4"),),
        ("tests/test_editor_styles.py::test_hostile_line_styles_never_reach_the_payload",),
        "a miter limit below 1 is sent",
    ),
    Mutation(
        "editor-payload-odd-dashes-dropped",
        "livesketch/webapp/sketches.py",
        (("values = values[:half]", "values = values"),),
        ("tests/test_editor_styles.py::test_hostile_line_styles_never_reach_the_payload",),
        "a long odd dash list the loader doubled is lost",
    ),
    Mutation(
        "editor-writes-round-caps",
        "static/editor.js",
        (('"stroke-linecap": s.linecap,', '"stroke-linecap": "round",'),),
        ("tests/test_editor_styles.py::test_an_uploaded_sketchs_line_styles_survive_the_editor_and_the_run",),
        "the editor writes round caps again",
    ),
    Mutation(
        "editor-writes-nonzero",
        "static/editor.js",
        (('if (s.fillRule !== "nonzero") attrs["fill-rule"] = s.fillRule;', ""),),
        ("tests/test_editor_styles.py::test_an_uploaded_sketchs_line_styles_survive_the_editor_and_the_run",),
        "the editor drops fill-rule evenodd",
    ),
    Mutation(
        "editor-drops-loaded-dashes",
        "static/editor.js",
        (("dashes: dashList(s.dashes),", "dashes: [],"),),
        ("tests/test_editor_styles.py::test_an_uploaded_sketchs_line_styles_survive_the_editor_and_the_run",),
        "loaded strokes become solid",
    ),
    Mutation(
        "editor-drops-loaded-miter-limit",
        "static/editor.js",
        (
            (
                "miterLimit: finite(s.miter_limit, 1, 1e6, LINE_DEFAULTS.miterLimit),",
                "miterLimit: LINE_DEFAULTS.miterLimit,",
            ),
        ),
        ("tests/test_editor_styles.py::test_an_uploaded_sketchs_line_styles_survive_the_editor_and_the_run",),
        "the miter limit is lost in the editor",
    ),
    Mutation(
        "editor-new-stroke-not-round",
        "static/editor.js",
        (("fillOpacity: 0, ...LINE_DEFAULTS });", 'fillOpacity: 0, ...LINE_DEFAULTS, linecap: "butt" });'),),
        ("tests/test_editor_styles.py::test_an_uploaded_sketchs_line_styles_survive_the_editor_and_the_run",),
        "strokes drawn in the editor lose round caps",
    ),
    # hardening, second round: exports and references
    Mutation(
        "export-gif-holds-every-frame",
        "livesketch/export/video.py",
        (
            (
                "    frames = iter_frames(animation, size) if frames is None else frames",
                "    frames = raster_frames(animation, size) if frames is None else frames",
            ),
        ),
        ("tests/test_harden_export.py::test_many_keyframes_export_frame_by_frame_in_bounded_memory",),
        "the GIF export rasterises every frame at once again",
    ),
    Mutation(
        "export-mp4-holds-every-frame",
        "livesketch/export/video.py",
        (
            (
                "        for frame in iter_frames(animation, size) if frames is None else frames:",
                "        for frame in raster_frames(animation, size) if frames is None else frames:",
            ),
        ),
        ("tests/test_harden_export.py::test_many_keyframes_export_frame_by_frame_in_bounded_memory",),
        "the MP4 export rasterises every frame at once again",
    ),
    Mutation(
        "export-save-holds-every-frame",
        "livesketch/export/outputs.py",
        (
            (
                "encoder.passing(video.iter_frames(animation, size))",
                "encoder.passing(video.raster_frames(animation, size))",
            ),
        ),
        ("tests/test_harden_export.py::test_many_keyframes_export_frame_by_frame_in_bounded_memory",),
        "a run's GIF + MP4 share an all-frames array again",
    ),
    Mutation(
        "export-frame-cap-ignored",
        "livesketch/export/animated.py",
        (("    if count > EXPORT_LIMITS.frames:", "    if count > 10**9:"),),
        ("tests/test_harden_export.py::test_past_the_frame_cap_every_frame_export_refuses_before_writing",),
        "GIF/MP4/frames exports take any keyframe count",
    ),
    Mutation(
        "export-pixel-cap-ignored",
        "livesketch/export/video.py",
        (("    if count * width * height > EXPORT_LIMITS.pixels:", "    if count * width * height > 2**62:"),),
        ("tests/test_harden_export.py::test_past_the_pixel_cap_an_export_is_refused_before_drawing",),
        "a GIF/MP4 of 5,000 frames at 4096 px starts drawing",
    ),
    Mutation(
        "export-fps-unchecked",
        "livesketch/export/video.py",
        (("    if not EXPORT_LIMITS.min_fps <= fps <= EXPORT_LIMITS.max_fps:", "    if False:"),),
        ("tests/test_harden_export.py::test_the_export_frame_rates_are_checked_whatever_made_the_animation",),
        "a dur of 1e-300 s or 1e20 h reaches Pillow's delay field and ffmpeg",
    ),
    Mutation(
        "export-cli-oserror-raw",
        "livesketch/cli/export.py",
        (("    except OSError as exc:  # a full disk", "    except LookupError as exc:  # a full disk"),),
        ("tests/test_harden_export.py::test_writes_that_fail_are_one_line",),
        "export to /dev/full, a folder or /proc/version is a traceback again",
    ),
    Mutation(
        "export-frames-into-a-file",
        "livesketch/export/frames.py",
        (("    if directory.exists() and not directory.is_dir():", "    if False:"),),
        ("tests/test_harden_export.py::test_writes_that_fail_are_one_line",),
        "--to frames into an existing file is not refused as such",
    ),
    Mutation(
        "export-mp4-into-a-pipe",
        "livesketch/export/video.py",
        (("        if self.path.exists() and not self.path.is_file():", "        if False:"),),
        ("tests/test_harden_export.py::test_an_mp4_is_never_written_into_a_pipe_or_a_device",),
        "ffmpeg opens a FIFO or a device as the MP4 (a FIFO blocks for ever)",
    ),
    Mutation(
        "export-mp4-exit-ignored",
        "livesketch/export/video.py",
        (("        if code != 0:", "        if False:"),),
        ("tests/test_harden_export.py::test_an_mp4_that_ffmpeg_fails_to_write_is_an_error_not_a_silent_file",),
        "ffmpeg's failure is ignored: a broken MP4 reported as written",
    ),
    Mutation(
        "export-mp4-path-as-url",
        "livesketch/export/video.py",
        (('f"file:{self.path}"]  # never a URL', "str(self.path)]  # never a URL"),),
        ("tests/test_harden_export.py::test_an_mp4_path_is_a_file_never_a_url",),
        "ffmpeg reads an output path like data:x.mp4 as a protocol",
    ),
    Mutation(
        "eval-clip-pickle-traceback",
        "livesketch/metrics/semantic.py",
        (("    except pickle.UnpicklingError:", "    except ZeroDivisionError:"),),
        ("tests/test_harden_export.py::test_a_pickled_clip_folder_is_refused_in_one_line",),
        "eval --clip of pickled weights is an UnpicklingError traceback",
    ),
    Mutation(
        "reference-pipe-read",
        "livesketch/optim/reference.py",
        (("    if not (path.is_dir() or path.is_file()):", "    if False:"),),
        ("tests/test_harden_reference.py::test_a_pipe_or_a_device_is_refused_at_once",),
        "a FIFO or device as fit reference is opened (blocks for ever)",
    ),
    Mutation(
        "reference-folder-pipe-read",
        "livesketch/optim/reference.py",
        (("        if not file.is_file():", "        if False:"),),
        ("tests/test_harden_reference.py::test_a_pipe_or_a_device_is_refused_at_once",),
        "a FIFO among a reference folder's frames is opened",
    ),
    Mutation(
        "reference-full-size-frames",
        "livesketch/optim/reference.py",
        (
            (
                "                fitted[i] = _fitted(files[i], size)",
                '                fitted[i] = Image.open(files[i]).convert("RGB")',
            ),
            (
                "    return np.stack([fitted[i] for i in wanted])",
                "    return np.stack([fit_square(fitted[i], size) for i in wanted])",
            ),
        ),
        ("tests/test_harden_reference.py::test_a_folder_of_large_pngs_is_read_at_the_run_size_in_bounded_memory",),
        "a folder's frames are all decoded at full size before scaling",
    ),
    Mutation(
        "reference-total-pixels-unchecked",
        "livesketch/optim/reference.py",
        (("    if total > MAX_TOTAL_PIXELS:", "    if False:"),),
        ("tests/test_harden_reference.py::test_the_total_pixel_cap_is_checked_from_the_headers",),
        "a folder's pixels to decode are not capped",
    ),
    Mutation(
        "reference-decodes-repeats",
        "livesketch/optim/reference.py",
        (("            if i not in fitted:", "            if True:"),),
        ("tests/test_harden_reference.py::test_each_sampled_file_is_decoded_once_and_scaled",),
        "a file sampled twice is decoded twice",
    ),
    # hardening, second round: the public API validates
    Mutation(
        "api-config-whole-counts",
        "livesketch/optim/config.py",
        (("checks.whole(getattr(self, name), name, least, getattr(LIMITS, name), error=AnimationError)", "pass"),),
        (
            API_REPORTED + "[nan-steps]",
            API_REPORTED + "[fractional-steps]",
        ),
        "steps, frames and size are not checked to be whole numbers in range",
    ),
    Mutation(
        "api-fps-bounds",
        "livesketch/optim/config.py",
        (("EXPORT_LIMITS.min_fps,\n            EXPORT_LIMITS.max_fps,", "0.0,\n            1e308,"),),
        (
            API + "test_the_cli_refuses_an_fps_no_export_plays_before_the_run[1e-320]",
            API_REPORTED + "[denormal-fps]",
        ),
        "a run's fps is not bounded by what its GIF and MP4 play",
    ),
    Mutation(
        "api-weight-bound",
        "livesketch/optim/config.py",
        (
            (
                "checks.number(getattr(self, name), name, 0, LIMITS.weight, error=AnimationError)",
                "checks.number(getattr(self, name), name, 0, 1e308, error=AnimationError)",
            ),
        ),
        (API_REPORTED + "[huge-weight]",),
        "the global weights have no upper bound",
    ),
    Mutation(
        "api-config-flags",
        "livesketch/optim/config.py",
        (("checks.flag(getattr(self, name), name, error=AnimationError)", "pass"),),
        (API_REPORTED + "[text-loop]",),
        "a string passes as a run's on/off setting",
    ),
    Mutation(
        "api-dtype-choice",
        "livesketch/optim/config.py",
        (('checks.choice(self.dtype, "dtype", DTYPES, error=AnimationError)', "pass"),),
        (API_REPORTED + "[list-dtype]",),
        "the prior's dtype is not checked with the settings",
    ),
    Mutation(
        "api-recipe-type",
        "livesketch/optim/recipes.py",
        (("if not isinstance(name, str) or name not in RECIPES:", "if name not in RECIPES:"),),
        (API_REPORTED + "[list-recipe]",),
        "an unhashable recipe raises TypeError",
    ),
    Mutation(
        "api-device-type",
        "livesketch/devices.py",
        (("if not isinstance(device, (str, torch.device)):", "if False:"),),
        (API_REPORTED + "[none-device]",),
        "a device that is not a name reaches torch.device",
    ),
    Mutation(
        "api-resample-frame-cap",
        "livesketch/animation.py",
        (
            (
                'count = checks.whole(num_frames, "num_frames", 1, EXPORT_LIMITS.frames, error=AnimationError)',
                'count = checks.whole(num_frames, "num_frames", 1, error=AnimationError)',
            ),
        ),
        (API_REPORTED + "[resample-past-export-frames]",),
        "resample makes more frames than an export writes",
    ),
    Mutation(
        "api-frame-points-budget",
        "livesketch/animation.py",
        (("if count * max(sketch.num_points, 1) > LIMITS.frame_points:", "if False:"),),
        (API + "test_resample_and_static_animation_keep_within_the_point_budget",),
        "resample and static_animation ignore the point budget (a MemoryError)",
    ),
    Mutation(
        "api-animation-fps",
        "livesketch/animation.py",
        (('fps = checks.positive(self.fps, "fps", error=AnimationError)', "fps = float(self.fps)"),),
        (API_REPORTED + "[none-fps]",),
        "an Animation's fps is converted unchecked",
    ),
    Mutation(
        "api-write-one-line",
        "livesketch/animation.py",
        (
            (
                "    except OSError as exc:\n        why = one_line(exc.strerror",
                "    except ZeroDivisionError as exc:\n        why = one_line(exc.strerror",
            ),
        ),
        (API + "test_a_failed_write_is_one_line",),
        "a failed write of an Animation method raises a raw OSError",
    ),
    Mutation(
        "api-save-flags",
        "livesketch/animation.py",
        (("checks.flag(wanted, name, error=AnimationError)", "pass"),),
        (API + "test_save_refuses_a_flag_that_is_not_true_or_false_before_writing",),
        "save takes any truthy value as a format flag",
    ),
    Mutation(
        "api-load-source-type",
        "livesketch/svg/load.py",
        (("if not isinstance(source, (str, bytes, bytearray, os.PathLike)):", "if False:"),),
        (API_REPORTED + "[none-source]",),
        "a source of the wrong type reaches Path()",
    ),
    Mutation(
        "api-load-canvas",
        "livesketch/svg/load.py",
        (
            (
                'checks.whole(canvas, "canvas", 1, LIMITS.canvas, error=SketchError)',
                'checks.whole(1, "canvas", 1, LIMITS.canvas, error=SketchError)',
            ),
        ),
        (API_REPORTED + "[zero-canvas]",),
        "load_svg's canvas is not checked (0 divides by zero)",
    ),
    Mutation(
        "api-render-supersample",
        "livesketch/raster/rasterizer.py",
        (('"supersample": (1, 16),', '"supersample": (1, None),'),),
        (API_REPORTED + "[huge-supersample]",),
        "render's supersample has no upper bound (an OverflowError)",
    ),
    Mutation(
        "api-render-finite-points",
        "livesketch/raster/rasterizer.py",
        (("if not bool(torch.isfinite(points.detach()).all()):", "if False:"),),
        (
            API_REPORTED + "[nan-points]",
            API_REPORTED + "[points-past-float32]",
        ),
        "render draws NaN or overflowing points as a blank frame",
    ),
    Mutation(
        "api-sketch-colour",
        "livesketch/sketch.py",
        (("rgb = _colour(color)", "rgb = np.asarray(color, dtype=np.float64)"),),
        (API_REPORTED + "[text-colour]",),
        "from_strokes converts its colour unchecked",
    ),
    Mutation(
        "api-animate-control",
        "livesketch/optim/animate.py",
        (("    control.validate()\n", "    pass\n"),),
        (API + "test_animate_checks_every_argument_before_any_work",),
        "animate's callback, cancel, out_dir, resume and pause_at go unchecked",
    ),
    Mutation(
        "api-animate-config-type",
        "livesketch/optim/animate.py",
        (("if config is not None and not isinstance(config, AnimateConfig):", "if False:"),),
        (API + "test_animate_checks_every_argument_before_any_work",),
        "animate takes a config of any type",
    ),
    Mutation(
        "api-fit-settings-before-reference",
        "livesketch/optim/fit.py",
        (("(config if config.frames is not None else replace(config, frames=1)).validate()", "pass"),),
        (API + "test_fit_checks_its_settings_before_the_reference_is_opened",),
        "fit opens the reference before checking its settings",
    ),
    Mutation(
        "api-load-prior-arguments",
        "livesketch/prior/loading.py",
        (("    check_arguments(name_or_path, num_frames, sds, resolution, chunk_size, encoder, checkpointing)\n", ""),),
        (API + "test_load_prior_refuses_hostile_arguments_before_looking_for_weights",),
        "load_prior looks for weights before checking its arguments",
    ),
    # hardening, second round: assemble, stroke styles, huge numbers
    Mutation(
        "assemble-clips-frames",
        "livesketch/cli/sketch.py",
        (
            ("first = load_svg(paths[0], clip_edge=False)", "first = load_svg(paths[0])"),
            ("frame = load_svg(path, clip_edge=False)", "frame = load_svg(path)"),
        ),
        (
            "tests/test_harden_assemble.py::test_assembled_frames_keep_the_geometry_past_the_canvas_edge",
            "tests/test_harden_assemble.py::test_the_assemble_command_writes_the_frames_as_drawn",
        ),
        "assemble reads frames as still sketches, cut at the canvas edge",
    ),
    Mutation(
        "sheet-int-digits",
        "livesketch/svg/css.py",
        (
            (
                "    except ValueError:\n        raise SketchError(",
                "    except ZeroDivisionError:\n        raise SketchError(",
            ),
        ),
        (
            "tests/test_harden_style.py::test_a_huge_number_in_a_style_sheet_is_one_line",
            "tests/test_harden_style.py::test_the_cli_and_the_page_refuse_a_huge_sheet_number_in_one_line",
        ),
        "a huge integer in a <style> sheet escapes as ValueError (traceback)",
    ),
    Mutation(
        "linecap-not-read",
        "livesketch/svg/style.py",
        (('("stroke-linecap", "linecap", LINECAPS),', '("stroke-linecap", "linecap", ()),'),),
        (
            "tests/test_harden_style.py::test_the_loader_keeps_caps_joins_miter_limits_dashes_and_fill_rules",
            "tests/test_harden_style.py::test_svg_exports_write_the_styles_back_and_read_back_the_same",
        ),
        "the loader drops stroke-linecap",
    ),
    Mutation(
        "svg-writes-round-caps",
        "livesketch/export/svg.py",
        (('    if cap != "round":\n', "    if False:\n"),),
        ("tests/test_harden_style.py::test_svg_exports_write_the_styles_back_and_read_back_the_same",),
        "the SVG exports write every cap round",
    ),
    Mutation(
        "svg-drops-dashes",
        "livesketch/export/svg.py",
        (("    if sketch.dashes[s]:\n", "    if False:\n"),),
        ("tests/test_harden_style.py::test_svg_exports_write_the_styles_back_and_read_back_the_same",),
        "the SVG exports write every stroke solid",
    ),
    Mutation(
        "svg-drops-evenodd",
        "livesketch/export/svg.py",
        (("            parts.append('fill-rule=\"evenodd\"')", "            pass"),),
        ("tests/test_harden_style.py::test_svg_exports_write_the_styles_back_and_read_back_the_same",),
        "the SVG exports write every fill nonzero",
    ),
    Mutation(
        "lottie-round-caps",
        "livesketch/export/lottie.py",
        (('"lc": _CAP[keyword(sketch.linecaps[s], LINECAPS)]', '"lc": 2'),),
        ("tests/test_harden_style.py::test_lottie_writes_caps_joins_miter_limit_dashes_and_fill_rule",),
        "Lottie writes every cap round",
    ),
    Mutation(
        "lottie-drops-dashes",
        "livesketch/export/lottie.py",
        (("    if sketch.dashes[s]:\n", "    if False:\n"),),
        ("tests/test_harden_style.py::test_lottie_writes_caps_joins_miter_limit_dashes_and_fill_rule",),
        "Lottie writes every stroke solid",
    ),
    Mutation(
        "lottie-nonzero",
        "livesketch/export/lottie.py",
        (('"r": _RULE[keyword(sketch.fill_rules[s], FILL_RULES)],', '"r": 1,'),),
        ("tests/test_harden_style.py::test_lottie_writes_caps_joins_miter_limit_dashes_and_fill_rule",),
        "Lottie writes every fill nonzero",
    ),
    Mutation(
        "line-style-unwarned",
        "livesketch/svg/load.py",
        (("            self._warn_line_style(style, subpaths, dashes)\n", "            pass\n"),),
        (
            "tests/test_harden_style.py::test_what_the_rasterizer_cannot_draw_is_warned_once_per_kind",
            "tests/test_cli_sketch.py::test_inspect_prints_the_summary",
        ),
        "caps, joins and dashes the rasterizer cannot draw are dropped from previews without a word",
    ),
    Mutation(
        "dashed-outline-cut",
        "livesketch/svg/load.py",
        (("        if runs and stroke.dashes:\n", "        if False:\n"),),
        ("tests/test_harden_style.py::test_a_dashed_outline_across_the_edge_is_kept_whole",),
        "a dashed outline across the edge is cut into runs that restart the dashes",
    ),
    Mutation(
        "overflowed-width-kept",
        "livesketch/svg/load.py",
        (("        if not all(math.isfinite(v) for v in (width, offset, *dashes)):\n", "        if False:\n"),),
        ("tests/test_harden_style.py::test_huge_numbers_elsewhere_are_one_line_too",),
        "a stroke width or dash overflowing to inf under a transform is kept",
    ),
    Mutation(
        "overlong-dasharray-kept",
        "livesketch/svg/style.py",
        (
            (
                "    if len(items) > MAX_DASHES:\n        return None, True\n",
                "    if False:\n        return None, True\n",
            ),
        ),
        ("tests/test_harden_style.py::test_an_overlong_dasharray_is_ignored_with_one_warning",),
        "a stroke-dasharray of any length is kept",
    ),
    Mutation(
        "evenodd-counted-nonzero",
        "livesketch/raster/winding.py",
        (("        _parity(winding, evenodd[first:last], offset, box_area)\n", "        pass\n"),),
        (
            "tests/test_harden_style.py::test_the_rasterizer_fills_by_the_strokes_rule_as_cairo",
            "tests/test_harden_style.py::test_inside_tiles_by_the_even_odd_rule_match_a_dense_count",
            "tests/test_harden_style.py::test_even_odd_and_non_zero_fills_in_one_scene_and_every_frame",
        ),
        "even-odd fills are counted by the non-zero rule",
    ),
    Mutation(
        "evenodd-not-passed",
        "livesketch/raster/rasterizer.py",
        (("fill_evenodd=layout.fill_evenodd if self._evenodd else None,", "fill_evenodd=None,"),),
        (
            "tests/test_harden_style.py::test_the_rasterizer_fills_by_the_strokes_rule_as_cairo",
            "tests/test_harden_style.py::test_even_odd_and_non_zero_fills_in_one_scene_and_every_frame",
        ),
        "the rasterizer fills every path by the non-zero rule",
    ),
    Mutation(
        "fill-ramp-on-every-edge",
        "livesketch/raster/kernel.py",
        (("            if len(rows):\n", "            if False:\n"),),
        (
            FILL_RULE + "test_a_self_overlapping_non_zero_star_has_no_seam",
            FILL_RULE + "test_two_overlapping_squares_in_one_path",
        ),
        "a fill's ramp uses every edge again, the inner ones too (the seam)",
    ),
    Mutation(
        "fill-ramp-side-flipped",
        "livesketch/raster/kernel.py",
        (
            (
                "return torch.where(winding.abs() > 1, torch.nan, -winding.to(dtype))",
                "return torch.where(winding.abs() > 1, torch.nan, winding.to(dtype))",
            ),
        ),
        (
            FILL_RULE + "test_a_self_overlapping_non_zero_star_has_no_seam",
            FILL_RULE + "test_two_overlapping_squares_in_one_path",
        ),
        "the boundary test takes the higher side of an edge for the lower one",
    ),
    Mutation(
        "fill-ramp-tie-ignored",
        "livesketch/raster/kernel.py",
        ((".add_(tie).mul_(u)", ".mul_(u)"),),
        (FILL_RULE + "test_a_self_overlapping_non_zero_star_has_no_seam",),
        "a pixel centre on an inner edge's line counts it as a boundary (a half-grey pixel)",
    ),
    Mutation(
        "fill-deep-never",
        "livesketch/raster/winding.py",
        (("[(wind.abs() > 1).any(1)]] = True", "[(wind.abs() > 1).any(1)]] = False"),),
        (
            FILL_RULE + "test_a_self_overlapping_non_zero_star_has_no_seam",
            "tests/test_raster_memory.py::test_inside_tiles_match_a_dense_winding_count",
        ),
        "no polygon is marked as winding twice, so no inner edge is left out",
    ),
    Mutation(
        "fill-deep-always",
        "livesketch/raster/winding.py",
        (
            (
                "deep = torch.zeros(polygons, dtype=torch.bool, device=device)",
                "deep = torch.ones(polygons, dtype=torch.bool, device=device)",
            ),
        ),
        ("tests/test_raster_memory.py::test_inside_tiles_match_a_dense_winding_count",),
        "every polygon's edges get the boundary test (simple fills pay for it)",
    ),
    Mutation(
        "fill-rules-swapped",
        "livesketch/raster/layout.py",
        (('[filled] == "evenodd"', '[filled] == "nonzero"'),),
        (
            FILL_RULE + "test_an_even_odd_star_is_hollow_like_cairos",
            FILL_RULE + "test_a_self_overlapping_non_zero_star_has_no_seam",
            FILL_RULE + "test_the_even_odd_rule_survives_load_export_and_reload",
        ),
        "even-odd fills are drawn by the non-zero rule and non-zero ones by the even-odd rule",
    ),
    Mutation(
        "eta-ignores-own-steps",
        "livesketch/webapp/tracking.py",
        (('own, measured = getattr(p, "step_s", None), getattr(p, "measured", 0)', "own, measured = None, 0"),),
        (PROGRESS + "test_the_bar_shows_from_the_start_and_the_time_left_follows_the_runs_own_steps",),
        "the page's time left ignores the run's own step times (the stored pace only)",
    ),
    Mutation(
        "eta-loop-session-average",
        "livesketch/optim/loop.py",
        (
            (
                "step_s = float(np.median(session[-RECENT_STEPS:])) / 1000.0",
                "step_s = (time.perf_counter() - t_session) / (done - start)",
            ),
        ),
        ("tests/test_animator.py::test_progress_callback_every_n_steps",),
        "the optimiser's time left is the session's average pace, not its recent median step",
    ),
    Mutation(
        "stall-notice-never-shown",
        "livesketch/webapp/phases.py",
        (("        if status.advanced and silent >= stall_s:\n", "        if False:\n"),),
        (PROGRESS + "test_a_run_without_steps_for_the_stall_time_says_so_and_the_notice_goes_with_the_next_step",),
        "a run silent for the stall time reads as running",
    ),
    Mutation(
        "queue-position-off-by-one",
        "livesketch/webapp/jobs.py",
        (("            job.position = ahead + i\n", "            job.position = ahead + i + 1\n"),),
        (PROGRESS + "test_waiting_runs_show_how_many_runs_are_ahead_in_the_line_and_the_list",),
        "a waiting run counts one run more ahead of it than there are",
    ),
    Mutation(
        "runs-list-own-state",
        "livesketch/webapp/handlers.py",
        (
            (
                "                state=now.key,\n                words=now.words,\n",
                "                state=status.state,\n                words=status.state,\n",
            ),
        ),
        (PROGRESS + "test_waiting_runs_show_how_many_runs_are_ahead_in_the_line_and_the_list",),
        "\"Your runs\" shows the record's raw state, not the progress line's phase",
    ),
    Mutation(
        "progress-only-at-previews",
        "livesketch/webapp/runs.py",
        (("        preview_every=1,", "        preview_every=app.preview_every,"),),
        (PROGRESS + "test_the_web_app_run_reports_every_step_and_builds_an_animation_only_for_previews",),
        "the page hears of a step only with a preview (no bar for the first preview_every steps)",
    ),
    Mutation(
        "page-video-512-again",
        "livesketch/webapp/results.py",
        (
            (
                'outputs.save(animation, run, {"css", "gif", "mp4"}, export_side(animation, export_size))',
                'outputs.save(animation, run, {"css", "gif", "mp4"}, 512)',
            ),
        ),
        (
            PAGE_DOWNLOADS + "test_the_gif_and_mp4_are_the_sketch_size_unless_another_is_picked",
            PAGE_FEEDBACK + "test_downloads_are_the_sketch_size_with_a_css_svg_and_copy_buttons_confirm",
        ),
        "a result's GIF and MP4 are 512 px whatever the sketch's size",
    ),
    Mutation(
        "page-video-size-ignored",
        "livesketch/webapp/forms.py",
        (("            export_size=self.export_size(),\n", "            export_size=None,\n"),),
        (PAGE_DOWNLOADS + "test_the_video_size_choice_is_the_sketch_size_or_one_offered",),
        "the Video size picked is ignored (always the sketch's own)",
    ),
    Mutation(
        "page-css-download-missing",
        "livesketch/webapp/results.py",
        (('    "animation_css.svg": "image/svg+xml",\n', ""),),
        (
            PAGE_DOWNLOADS + "test_a_result_offers_the_css_animated_svg_beside_the_smil_one",
            PAGE_FEEDBACK + "test_downloads_are_the_sketch_size_with_a_css_svg_and_copy_buttons_confirm",
        ),
        "the page offers no CSS-animated SVG",
    ),
    Mutation(
        "page-css-not-written",
        "livesketch/webapp/results.py",
        (('outputs.save(animation, run, {"css", "gif", "mp4"},', 'outputs.save(animation, run, {"gif", "mp4"},'),),
        (PAGE_DOWNLOADS + "test_a_result_offers_the_css_animated_svg_beside_the_smil_one",),
        "a published result has no CSS-animated SVG",
    ),
    Mutation(
        "page-old-results-dropped",
        "livesketch/webapp/results.py",
        (
            (
                "required = (name for name in DOWNLOADS if name not in LATER_DOWNLOADS)",
                "required = iter(DOWNLOADS)",
            ),
        ),
        (PAGE_DOWNLOADS + "test_a_result_stored_before_the_css_svg_is_kept_and_lists_what_it_has",),
        "a restart deletes every result stored before the CSS SVG was offered",
    ),
    Mutation(
        "page-refusal-keeps-file-box",
        "livesketch/webapp/handlers.py",
        (
            (
                'return gr.skip(), views.message(f"Upload refused: {exc}", "error"), None',
                'return gr.skip(), views.message(f"Upload refused: {exc}", "error"), gr.skip()',
            ),
        ),
        (
            "tests/test_server_guard.py::test_a_refused_upload_is_deleted_from_the_upload_folder",
            PAGE_FEEDBACK + "test_a_refused_upload_is_shown_beside_its_box_which_is_emptied",
        ),
        "a refused upload's name stays in the file box",
    ),
    Mutation(
        "page-refusal-out-of-view",
        "static/reveal.js",
        (('      refusal.scrollIntoView({ block: "nearest" });\n', ""),),
        (PAGE_FEEDBACK + "test_a_refused_upload_is_shown_beside_its_box_which_is_emptied",),
        "a refusal stays below the fold under the upload box",
    ),
    Mutation(
        "page-example-out-of-view",
        "static/reveal.js",
        (("      window.scrollBy({ top: top - (window.innerHeight - (bottom - top)) / 2 });\n", ""),),
        (PAGE_FEEDBACK + "test_an_example_click_brings_the_editor_and_run_into_view",),
        "a picked example leaves the editor and Run off screen",
    ),
    Mutation(
        "page-copy-never-confirms",
        "static/copy.js",
        (('      say(button, "Copied", SHOWN_MS);\n', ""),),
        (PAGE_FEEDBACK + "test_downloads_are_the_sketch_size_with_a_css_svg_and_copy_buttons_confirm",),
        "a copy button copies without a word",
    ),
    Mutation(
        "page-copy-refusal-silent",
        "static/copy.js",
        (("      return commandCopy(text);\n", "      return true;\n"),),
        (PAGE_FEEDBACK + "test_downloads_are_the_sketch_size_with_a_css_svg_and_copy_buttons_confirm",),
        "a refused clipboard is reported as copied",
    ),
    Mutation(
        "grad-subset-ignored",
        "livesketch/prior/latents.py",
        (("    if grad_frames is None:\n        out = _encode_chunks", "    if True:\n        out = _encode_chunks"),),
        (
            "tests/test_encoder_subset.py::test_only_the_chosen_frames_encoder_path_gets_a_gradient",
            "tests/test_encoder_subset.py::test_the_prior_differentiates_k_frames_a_step_chosen_afresh_from_its_generator",
        ),
        "every frame gets encoder gradients whatever k is",
    ),
    Mutation(
        "grad-subset-none",
        "livesketch/prior/latents.py",
        (("chosen[grad_frames.cpu()] = True", "chosen[grad_frames.cpu()] = False"),),
        ("tests/test_encoder_subset.py::test_only_the_chosen_frames_encoder_path_gets_a_gradient",),
        "no frame gets encoder gradients when k < F",
    ),
    Mutation(
        "grad-subset-unordered",
        "livesketch/prior/latents.py",
        (("return torch.cat([kept, rest])[order]", "return torch.cat([kept, rest])"),),
        ("tests/test_encoder_subset.py::test_only_the_chosen_frames_encoder_path_gets_a_gradient",),
        "the latents come back with the frames with gradients first, not in frame order",
    ),
    Mutation(
        "grad-subset-rest-dropped",
        "livesketch/prior/latents.py",
        (("return torch.cat([kept, rest])[order]", "return torch.cat([kept, torch.zeros_like(rest)])[order]"),),
        ("tests/test_encoder_subset.py::test_only_the_chosen_frames_encoder_path_gets_a_gradient",),
        "the frames encoded without gradients are dropped (zero latents)",
    ),
    Mutation(
        "grad-subset-fixed-choice",
        "livesketch/prior/latents.py",
        (
            (
                "torch.randperm(frames, generator=generator, device=device)[:k]",
                "torch.arange(frames, device=device)[:k]",
            ),
        ),
        (
            "tests/test_encoder_subset.py::test_the_choice_is_k_distinct_frames_varying_per_step_and_reproducible",
            "tests/test_encoder_subset.py::test_the_prior_differentiates_k_frames_a_step_chosen_afresh_from_its_generator",
        ),
        "the same first k frames get encoder gradients every step",
    ),
    Mutation(
        "grad-subset-draws-at-full",
        "livesketch/prior/latents.py",
        (("    if k is None or k >= frames:\n        return None", "    if k is None:\n        return None"),),
        (
            "tests/test_encoder_subset.py::test_k_of_at_least_the_frame_count_draws_nothing",
            "tests/test_encoder_subset.py::test_k_at_least_the_frame_count_is_the_full_path_exactly",
        ),
        "k >= F still draws a choice (the generator's later draws differ from the full path's)",
    ),
    Mutation(
        "grad-subset-not-passed",
        "livesketch/optim/animate.py",
        (("encoder_gradients(prior, config.encoder_grad_frames)", "encoder_gradients(prior, None)"),),
        ("tests/test_encoder_subset.py::test_the_run_passes_its_setting_to_the_prior_and_records_it",),
        "animate never hands the run's encoder_grad_frames to the prior",
    ),
    Mutation(
        "grad-subset-unchecked",
        "livesketch/optim/config.py",
        (
            (
                'checks.whole(self.encoder_grad_frames, "encoder_grad_frames", 1, LIMITS.frames, error=AnimationError)',
                "pass",
            ),
        ),
        ("tests/test_encoder_subset.py::test_the_setting_defaults_to_the_recipes_and_is_validated",),
        "encoder_grad_frames 0, 2.5 or a string pass validation",
    ),
    Mutation(
        "grad-subset-uncounted",
        "livesketch/bench/flops.py",
        (("prior.grad_frames = grad_frames", "prior.grad_frames = None"),),
        ("tests/test_encoder_subset.py::test_bench_flops_counts_the_encoder_backward_for_k_frames_only",),
        "bench flops counts the encoder backward for every frame whatever k is",
    ),
    Mutation(
        "grad-subset-auto-all-frames",
        "livesketch/prior/diffusers_prior.py",
        (("frames = min(self.grad_frames or self.num_frames, self.num_frames)", "frames = self.num_frames"),),
        ("tests/test_encoder_subset.py::test_auto_checkpointing_weighs_only_the_frames_with_gradients",),
        "auto checkpointing weighs every frame's activations though only k keep them",
    ),
    Mutation(
        "reading-ignores-negation",
        "livesketch/vocabulary.py",
        (("            negation = negation or token in NEGATIONS\n", "            negation = False\n"),),
        (PROMPT + "test_a_negated_phrase_is_said_to_be_read_as_the_motion_all_the_same",),
        "a negated phrase is read as plainly understood",
    ),
    Mutation(
        "reading-negation-runs-on",
        "livesketch/vocabulary.py",
        (("        if token in _CLAUSE_ENDS:\n            negation = False\n", "        if token in _CLAUSE_ENDS:\n"),),
        (PROMPT + "test_a_negation_reaches_the_end_of_its_clause_only",),
        "a negation reaches past the end of its clause",
    ),
    Mutation(
        "reading-takes-prefixes",
        "livesketch/vocabulary.py",
        (
            (
                "if tokens[i : i + len(pm[0])] == pm[0]",
                'if " ".join(tokens[i:]).startswith(" ".join(pm[0]))',
            ),
        ),
        (PROMPT + "test_paraphrases_are_none_of_its_phrases_and_the_message_lists_them",),
        "a phrase is found as a prefix of longer words (moving upward reads as moving up)",
    ),
    Mutation(
        "reading-several-as-one",
        "livesketch/vocabulary.py",
        (("        if len(phrases) == 1:\n", "        if len(phrases) >= 1:\n"),),
        (PROMPT + "test_several_motions_are_named_and_said_to_be_one_too_many",),
        "several motions in one prompt are reported as the first one alone",
    ),
    Mutation(
        "reading-without-vocabulary",
        "livesketch/vocabulary.py",
        (
            (
                "return read(prompt, vocabulary) if vocabulary is not None else None",
                'return read(prompt, vocabulary or {"still": "staying still"})',
            ),
        ),
        (
            PROMPT + "test_priors_without_a_declaration_say_nothing",
            "tests/test_cli_animate.py::test_a_prior_without_a_vocabulary_says_nothing_of_the_prompt",
        ),
        "a prior that declares no vocabulary still gets a reading",
    ),
    Mutation(
        "page-reading-without-vocabulary",
        "livesketch/webapp/prompting.py",
        (
            (
                "        return declared_vocabulary(name)\n",
                '        return declared_vocabulary(name) or declared_vocabulary("toy")\n',
            ),
        ),
        (PAGE_PROMPT + "test_a_prior_without_a_vocabulary_and_fit_get_no_line",),
        "the page reads the prompt of a prior without a vocabulary against the toy one's",
    ),
    Mutation(
        "cli-no-reading-note",
        "livesketch/cli/animate.py",
        (("        _note_reading(text, args.prior)\n", "        pass\n"),),
        ("tests/test_cli_animate.py::test_the_toy_prior_says_what_it_understood_before_the_run_and_in_run_json",),
        "animate prints no note of what the prior understood",
    ),
    Mutation(
        "run-json-no-reading",
        "livesketch/optim/animate.py",
        (('        info["prompt_reading"] = reading.record()\n', "        pass\n"),),
        ("tests/test_cli_animate.py::test_the_toy_prior_says_what_it_understood_before_the_run_and_in_run_json",),
        "run.json and Animation.info lose the prompt reading",
    ),
    Mutation(
        "page-run-no-reading",
        "livesketch/webapp/runs.py",
        (("        notes = [reading.sentence()] if reading is not None else []\n", "        notes = []\n"),),
        (PAGE_PROMPT + "test_a_run_with_the_toy_prior_carries_the_line_and_one_without_a_vocabulary_none",),
        "a page run's progress does not carry the prompt reading",
    ),
    Mutation(
        "page-reading-stale-on-prior-change",
        "livesketch/webapp/ui.py",
        (("        prior_choice.change(**reading_event)\n", ""),),
        ("tests/test_app_browser.py::test_the_prompt_is_read_against_the_chosen_prior_and_its_examples_follow_it",),
        "the line below the prompt and prior choice is not refreshed when the prior choice changes",
    ),
    Mutation(
        "page-examples-stay",
        "livesketch/webapp/handlers.py",
        (("gr.update(visible=value == shown)", "gr.update(visible=value == example_sets[0])"),),
        (PAGE_PROMPT + "test_placeholder_and_examples_follow_the_prior_choice",),
        "switching the prior leaves the configured prior's examples shown",
    ),
    Mutation(
        "page-placeholder-stays",
        "livesketch/webapp/handlers.py",
        (("gr.update(placeholder=placeholder)", 'gr.update(placeholder="The cat is playing.")'),),
        (PAGE_PROMPT + "test_placeholder_and_examples_follow_the_prior_choice",),
        "the prompt's placeholder is the paper's prompt whatever the prior",
    ),
    Mutation(
        "toy-examples-paper-prompts",
        "livesketch/webapp/prompting.py",
        (
            (
                "    if not words:\n        return [[str(EXAMPLES / name), prompts[name]]",
                "    if True:\n        return [[str(EXAMPLES / name), prompts[name]]",
            ),
        ),
        (PAGE_PROMPT + "test_toy_examples_are_one_phrase_each_and_the_others_the_papers_kind",),
        "the toy prior's examples keep prompts outside its vocabulary",
    ),
    Mutation(
        "empty-prompt-hint-fixed",
        "livesketch/webapp/forms.py",
        (
            (
                "example = prompting.example_prompt(prompting.prior_vocabulary(name))",
                'example = "The cat is playing."',
            ),
        ),
        (PAGE_PROMPT + "test_the_empty_prompt_refusal_gives_an_example_the_chosen_prior_takes",),
        "the empty-prompt refusal gives the paper's prompt to a toy prior",
    ),
    Mutation(
        "empty-prompt-refusal-stays",
        "livesketch/webapp/handlers.py",
        ((', "" if typed and refused else gr.skip()\n', ", gr.skip()\n"),),
        (PAGE_PROMPT + "test_typing_a_prompt_clears_the_empty_prompt_refusal_only",),
        "the empty-prompt refusal stays after a prompt is typed",
    ),
    Mutation(
        "motion-returns-dropped",
        "livesketch/metrics/motion_classes.py",
        (
            (
                "return span >= threshold and inside and abs(float(track[-1] - track[0])) <= span / 2.0",
                "return span >= threshold",
            ),
        ),
        (
            MOTION_CLASSES + "test_a_one_way_translation_is_not_bouncing",
            MOTION_CLASSES + "test_a_half_sway_that_does_not_come_back_is_not_swaying",
        ),
        "a one-way move whose range passes counts as periodic (goes and comes back)",
    ),
    Mutation(
        "motion-wave-travel-dropped",
        "livesketch/metrics/motion_classes.py",
        (
            (
                "return bool(steady) and abs(float(steps.sum())) >= WAVE_TRAVEL and amplitude >= WAVE",
                "return amplitude >= WAVE",
            ),
        ),
        (MOTION_CLASSES + "test_a_standing_wave_is_not_waving",),
        "a standing wave (no travel) is named waving",
    ),
    Mutation(
        "motion-explained-ignored",
        "livesketch/metrics/motion_classes.py",
        (("if share is not None and share >= EXPLAINED}", "if share is not None}"),),
        (MOTION_CLASSES + "test_a_flap_buried_in_noise_is_not_flapping",),
        "a non-rigid motion is named however little of the residual its generators explain",
    ),
    Mutation(
        "motion-rigid-first",
        "livesketch/metrics/motion_classes.py",
        (
            (
                "    named = non_rigid(frames, canvas)\n    if named is not None:\n        return named\n",
                "    if rigid(frames, canvas) not in ('still', 'unclear'):\n        return rigid(frames, canvas)\n"
                "    named = non_rigid(frames, canvas)\n    if named is not None:\n        return named\n",
            ),
        ),
        (MOTION_CLASSES + "test_non_rigid_and_periodic_motions_win_over_a_drift",),
        "the rigid motions are checked before the non-rigid and periodic ones",
    ),
    Mutation(
        "eval-motion-unnamed",
        "livesketch/metrics/report.py",
        (('"motion": classify(frames, float(sketch.canvas)),', '"motion": "unclear",'),),
        ("tests/test_eval_cli.py::test_eval_and_the_page_name_the_motion_with_its_phrase",),
        "eval's row and text name no motion",
    ),
    Mutation(
        "world-wave-standing",
        "livesketch/prior/toy/world.py",
        (
            (
                "np.sin(2.0 * math.pi * u - 2.0 * math.pi * f / frames)",
                "np.sin(2.0 * math.pi * u) * np.sin(2.0 * math.pi * f / frames)",
            ),
        ),
        ("tests/test_toy_world.py::test_every_world_motion_is_named_as_itself",),
        "the world's wave stands instead of travelling",
    ),
    Mutation(
        "world-all-motions-by-default",
        "livesketch/prior/toy/world.py",
        (("    motions: tuple[str, ...] = RIGID\n", "    motions: tuple[str, ...] = tuple(MOTIONS)\n"),),
        ("tests/test_toy_world.py::test_the_world_draws_the_motions_its_config_lists",),
        "a stage that lists no motions draws all fifteen (the six stages' worlds change)",
    ),
    Mutation(
        "page-motion-unnamed",
        "livesketch/webapp/handlers.py",
        (("            name_motion(animation),\n", ""),),
        ("tests/test_app_browser.py::test_draw_run_preview_result_download_share",),
        "the page's motion summary names no motion",
    ),
    Mutation(
        "in-view-first-frame-only",
        "livesketch/bench/follow.py",
        (
            (
                'start["ink_outside_pct"] = float(np.max(ink_outside(sketch, frames))) * 100.0',
                'start["ink_outside_pct"] = float(ink_outside(sketch, frames)[0]) * 100.0',
            ),
        ),
        ("tests/test_metrics_in_view.py::test_bench_follow_reports_the_worst_frame_from_the_written_animation",),
        "bench follow's ink outside is the first frame's, not the worst frame's",
    ),
    Mutation(
        "in-view-margin-ignored",
        "livesketch/bench/follow.py",
        (('roomy = [r for r in results if r["margin_pct"] >= ROOM_PCT]', "roomy = list(results)"),),
        (
            "tests/test_metrics_in_view.py::test_the_summaries_count_only_the_pairs_they_name",
            "tests/test_prior_claims.py::test_the_statements_say_the_figures_of_the_file",
        ),
        "the worst ink outside counts the pairs with no room toward the edge too",
    ),
    Mutation(
        "in-view-margin-ahead-only",
        "livesketch/metrics/in_view.py",
        (
            (
                "free = min(room[motion], room[BEHIND[motion]]) if motion in EDGES",
                "free = room[motion] if motion in EDGES",
            ),
        ),
        ("tests/test_metrics_in_view.py::test_margin_along_the_path_of_motion",),
        "a move's margin is the room ahead only, not behind it too",
    ),
    Mutation(
        "in-view-width-ignored",
        "livesketch/metrics/in_view.py",
        (
            (
                "ink = lengths * np.where(drawn, widths, 0.0)[None, :, None]",
                "ink = lengths * np.where(drawn, 1.0, 0.0)[None, :, None]",
            ),
        ),
        ("tests/test_metrics_in_view.py::test_ink_is_weighted_by_width_and_drawn_strokes_only",),
        "ink is counted by length alone, not by the stroke's width",
    ),
    Mutation(
        "claims-hard-coded",
        "livesketch/prior/claims.py",
        (
            (
                "{overall['median_translation_pct']:.0f} % of the canvas side",
                "30 % of the canvas side",
            ),
            (
                '    worst = overall["size_change_pct"]["worst"]\n',
                "    worst = 8.0\n",
            ),
        ),
        (
            "tests/test_prior_claims.py::test_the_statements_say_the_figures_of_the_file",
            "tests/test_prior_claims.py::test_other_figures_give_other_statements",
        ),
        "the sentences about a prior say fixed numbers, not its follow.json's",
    ),
    Mutation(
        "claims-without-file",
        "livesketch/webapp/views.py",
        (
            (
                'measured = "".join(f" {html.escape(line)}" for line in statements(prior))',
                'measured = "".join(f" {html.escape(line)}" for line in statements("toy"))',
            ),
        ),
        ("tests/test_prior_claims.py::test_no_file_no_statements",),
        "the page states the toy prior's figures for a prior folder without follow.json",
    ),
    Mutation(
        "flow-target-sign-flipped",
        "livesketch/prior/flow_sds.py",
        (("    return noise - latents\n", "    return latents - noise\n"),),
        (
            "tests/test_flow_sds.py::test_the_velocity_target_points_from_the_latents_to_the_noise",
            "tests/test_flow_sds.py::test_flow_sds_steps_lead_free_latents_to_the_target",
        ),
        "flow SDS compares the guided velocity with z - e instead of the flow's e - z",
    ),
    Mutation(
        "flow-timestep-not-scaled",
        "livesketch/prior/flow_sds.py",
        (("    return TIMESTEPS * sigma\n", "    return sigma\n"),),
        (
            "tests/test_flow_sds.py::test_model_timestep_is_a_thousand_times_the_level",
            "tests/test_wan_prior.py::test_one_sds_step_passes_1000_s_and_reaches_the_frames",
        ),
        "the Wan transformer is given the level s as its timestep instead of 1000 s",
    ),
    Mutation(
        "wan-latents-not-normalised",
        "livesketch/prior/wan_latents.py",
        (("    return (latents - mean) * inverse_std\n", "    return latents\n"),),
        ("tests/test_wan_prior.py::test_latents_are_normalised_as_diffusers_wan_video_to_video_pipeline_does",),
        "Wan latents reach the transformer without the VAE's latents_mean / latents_std",
    ),
    Mutation(
        "flow-guidance-halves-swapped",
        "livesketch/prior/flow_sds.py",
        (
            (
                "velocity_uncond, velocity_cond = predict_both(",
                "velocity_cond, velocity_uncond = predict_both(",
            ),
        ),
        ("tests/test_flow_sds.py::test_one_evaluation_guides_weights_and_hands_the_gradient_to_autograd",),
        "flow SDS guides away from the prompt: the unconditional and conditional halves swapped",
    ),
    Mutation(
        "groups-scored-with-the-scene-prompt",
        "livesketch/optim/animate.py",
        (
            (
                "return [(name, strokes, prompts.get(name, prompt)) for name, strokes in sketch.groups()]",
                "return [(name, strokes, prompt or prompts.get(name)) for name, strokes in sketch.groups()]",
            ),
        ),
        ("tests/test_scene_groups.py::test_a_group_without_a_prompt_follows_the_scene_or_stays_as_drawn",),
        "a group with its own prompt is scored with the scene prompt when there is one",
    ),
    Mutation(
        "group-views-one-prompt",
        "livesketch/optim/animate.py",
        (
            (
                "texts = [embeddings[text] for text in views.prompts]",
                "texts = [embeddings[views.prompts[0]] for text in views.prompts]",
            ),
        ),
        ("tests/test_scene_groups.py::test_each_group_follows_its_own_prompt",),
        "every view of a scene is scored against the first group's prompt",
    ),
    Mutation(
        "group-ids-unsanitised",
        "livesketch/svg/load.py",
        (
            (
                "names = groups.unique([groups.sanitise(label) for label in raw])",
                "names = groups.unique(raw)",
            ),
        ),
        (
            "tests/test_groups.py::test_hostile_ids_are_sanitised_made_distinct_and_said_once",
            "tests/test_group_outputs.py::test_hostile_ids_reach_no_output_raw",
        ),
        "a file's group ids are kept as written (markup, quotes) instead of sanitised",
    ),
    Mutation(
        "groups-not-written",
        "livesketch/export/svg.py",
        (
            (
                "    if not sketch.grouped:\n        return [(None, range(sketch.num_strokes))]",
                "    if sketch.grouped or not sketch.grouped:\n        return [(None, range(sketch.num_strokes))]",
            ),
        ),
        ("tests/test_group_outputs.py::test_every_svg_writes_each_groups_paths_inside_its_g",),
        "the SVG outputs drop the groups: every path written outside any <g id>",
    ),
)


def copy_repository(dest: Path) -> None:
    """The working tree without git metadata, caches or outputs; links stay links (the package's
    ``webapp/static`` points at the top-level ``static/``, so a mutant there reaches the package)."""
    ignore = shutil.ignore_patterns(
        ".git", "__pycache__", ".pytest_cache", "*.egg-info", "results", "out", "node_modules", ".venv"
    )
    shutil.copytree(ROOT, dest, ignore=ignore, symlinks=True)


def apply(copy: Path, mutation: Mutation) -> str | None:
    """Write the mutated file into ``copy``; return the original text, or None when stale."""
    path = copy / mutation.file
    original = path.read_text(encoding="utf-8")
    text = original
    for old, new in mutation.edits:
        if text.count(old) != 1:
            return None
        text = text.replace(old, new)
    path.write_text(text, encoding="utf-8")
    return original


def run_tests(copy: Path, tests: tuple[str, ...], timeout: float) -> tuple[bool, float]:
    """(passed, seconds) of pytest on ``tests`` in ``copy``; a timeout counts as failed."""
    env = {**os.environ, "PYTHONPATH": str(copy), "PYTHONDONTWRITEBYTECODE": "1"}
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *tests]
    start = time.perf_counter()
    try:
        done = subprocess.run(cmd, cwd=copy, env=env, capture_output=True, text=True, timeout=timeout)
        passed = done.returncode == 0
    except subprocess.TimeoutExpired:
        passed = False
    return passed, time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run these mutations only")
    parser.add_argument(
        "--list", action="store_true", help="print the mutations (and whether each still applies) and exit"
    )
    parser.add_argument(
        "--timeout",
        type=float,
        default=1800.0,
        help="seconds per mutant's pytest run (default 1800; the baseline gets this per selection)",
    )
    parser.add_argument("--no-baseline", action="store_true", help="skip the unmutated run of the selected tests")
    parser.add_argument("--jobs", type=int, default=1, help="mutants checked at once, each in its own copy (default 1)")
    args = parser.parse_args(argv)
    chosen = [m for m in MUTATIONS if not args.only or m.name in args.only]
    unknown = set(args.only or ()) - {m.name for m in MUTATIONS}
    if unknown:
        parser.error(f"unknown mutation(s): {', '.join(sorted(unknown))}; see --list")
    if args.list:
        for m in chosen:
            text = (ROOT / m.file).read_text(encoding="utf-8")
            state = "applies" if all(text.count(old) == 1 for old, _ in m.edits) else "STALE"
            print(f"{m.name:28} {m.file:36} {state:8} {m.what}")
        return 0
    with tempfile.TemporaryDirectory(prefix="livesketch-mutate-") as tmp:
        copies = [Path(tmp) / f"repo{k}" for k in range(max(1, args.jobs))]
        for copy in copies:
            copy_repository(copy)
        if not args.no_baseline:
            selection = tuple(dict.fromkeys(t for m in chosen for t in m.tests))
            passed, seconds = run_tests(copies[0], selection, args.timeout * len(selection))
            print(
                f"baseline (unmutated, {len(selection)} selections): {'pass' if passed else 'FAIL'} in {seconds:.0f} s"
            )
            if not passed:
                print("the selected tests fail without any mutation; fix them first", file=sys.stderr)
                return 2
        free = list(copies)

        def check(m: Mutation) -> tuple[Mutation, str, float]:
            copy = free.pop()  # one worker per copy: a copy carries one mutation at a time
            try:
                original = apply(copy, m)
                if original is None:
                    return m, "stale", 0.0
                try:
                    passed, seconds = run_tests(copy, m.tests, args.timeout)
                finally:
                    (copy / m.file).write_text(original, encoding="utf-8")
                print(
                    f"  {m.name}: {'survived' if passed else 'killed'} ({seconds:.0f} s)", file=sys.stderr, flush=True
                )
                return m, "survived" if passed else "killed", seconds
            finally:
                free.append(copy)

        with concurrent.futures.ThreadPoolExecutor(len(copies)) as pool:
            rows = list(pool.map(check, chosen))
    print("| mutation | file | result | s | what |\n| --- | --- | --- | --- | --- |")
    for m, result, seconds in rows:
        print(f"| {m.name} | {m.file} | {result} | {seconds:.0f} | {m.what} |")
    results = {r for _, r, _ in rows}
    return 2 if "stale" in results else 1 if "survived" in results else 0


if __name__ == "__main__":
    sys.exit(main())
