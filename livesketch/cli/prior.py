"""``livesketch prior ...``: write the tiny test checkpoint, train the toy prior, or check that a prior loads."""

from __future__ import annotations

import argparse
import json
import time


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``prior make-tiny``, ``prior train-toy`` and ``prior check``."""
    parser = subparsers.add_parser("prior", help="text-to-video prior utilities")
    inner = parser.add_subparsers(dest="prior_command", required=True, metavar="ACTION")

    tiny = inner.add_parser(
        "make-tiny",
        help="write a tiny random TextToVideoSD checkpoint (for tests and dry runs; its motion means nothing)",
    )
    tiny.add_argument("directory", help="folder to write the checkpoint into")
    tiny.add_argument("--seed", type=int, default=0, help="seed of the random weights (default 0)")
    tiny.set_defaults(func=_make_tiny)

    toy = inner.add_parser(
        "train-toy",
        help="train the toy prior (procedural line drawings, nine motions) on this machine and write it into DIR",
    )
    toy.add_argument("directory", help="folder to write the checkpoint, its settings, times and loss curve into")
    toy.add_argument("--steps", type=int, default=None, help="UNet training steps (default: the shipped prior's)")
    toy.add_argument("--seed", type=int, default=None, help="seed of the world and the training (default 0; with --init, the next stage's)")
    toy.add_argument("--threads", type=int, default=None, help="torch CPU threads (default torch's; 1 is faster on a busy machine)")
    toy.add_argument(
        "--init",
        default=None,
        metavar="FOLDER",
        help="continue from a folder written by train-toy with the settings of the shipped prior's next stage (train.STAGES)",
    )
    toy.set_defaults(func=_train_toy)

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


def _train_toy(args: argparse.Namespace) -> int:
    import torch

    from livesketch.prior.toy.train import TrainConfig, next_stage, train_toy

    if args.threads is not None:
        torch.set_num_threads(args.threads)
    given = {k: v for k, v in (("seed", args.seed), ("steps", args.steps)) if v is not None}
    config = TrainConfig(**(next_stage(args.init) | given | {"init": args.init})) if args.init else TrainConfig(**given)
    folder = train_toy(args.directory, config)
    print(folder)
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
