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
        (("noise_uncond, noise_cond = both.chunk(2)", "noise_cond, noise_uncond = both.chunk(2)"),),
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
    # Controls: bugs the suite already caught when the audit was made; they must stay killed.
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
        (("noise_uncond, noise_cond = both.chunk(2)", "noise_cond, noise_uncond = both.chunk(2)"),),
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
)


def copy_repository(dest: Path) -> None:
    """The working tree without git metadata, caches or outputs."""
    ignore = shutil.ignore_patterns(
        ".git", "__pycache__", ".pytest_cache", "*.egg-info", "results", "out", "node_modules", ".venv"
    )
    shutil.copytree(ROOT, dest, ignore=ignore)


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
