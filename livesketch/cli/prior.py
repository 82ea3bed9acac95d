"""``livesketch prior ...``: write the tiny test checkpoint, or check that a prior loads."""

from __future__ import annotations

import argparse
import json
import time


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``prior make-tiny`` and ``prior check``."""
    parser = subparsers.add_parser("prior", help="text-to-video prior utilities")
    inner = parser.add_subparsers(dest="prior_command", required=True, metavar="ACTION")

    tiny = inner.add_parser(
        "make-tiny",
        help="write a tiny random TextToVideoSD checkpoint (for tests and dry runs; its motion means nothing)",
    )
    tiny.add_argument("directory", help="folder to write the checkpoint into")
    tiny.add_argument("--seed", type=int, default=0, help="seed of the random weights (default 0)")
    tiny.set_defaults(func=_make_tiny)

    check = inner.add_parser("check", help="load a prior, encode an empty prompt, print a one-line JSON summary")
    check.add_argument(
        "prior",
        nargs="?",
        default=None,
        help="Hugging Face model id or local diffusers folder (default: $LIVESKETCH_PRIOR or the paper's ModelScope model)",
    )
    check.add_argument("--device", default="auto", help="auto, cpu, cuda, cuda:N (default auto)")
    check.add_argument("--dtype", default="auto", choices=("auto", "float16", "bfloat16", "float32"))
    check.set_defaults(func=_check)


def _make_tiny(args: argparse.Namespace) -> int:
    from livesketch.prior import make_tiny

    print(make_tiny(args.directory, seed=args.seed))
    return 0


def _check(args: argparse.Namespace) -> int:
    from livesketch.prior import load_prior

    start = time.perf_counter()
    prior = load_prior(args.prior, device=args.device, dtype=args.dtype)
    embedding = prior.encode_prompt("")
    summary = prior.summary() | {
        "text_embedding": list(embedding.cond.shape[1:]),
        "load_s": round(time.perf_counter() - start, 2),
    }
    print(json.dumps(summary))
    return 0
