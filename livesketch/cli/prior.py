"""``livesketch prior ...``: write the tiny test checkpoint, train the toy prior, or check that a prior loads."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``prior make-tiny``, ``prior train-toy`` and ``prior check``."""
    parser = subparsers.add_parser("prior", help="text-to-video prior utilities")
    inner = parser.add_subparsers(dest="prior_command", required=True, metavar="ACTION")

    tiny = inner.add_parser(
        "make-tiny",
        help="write a tiny random TextToVideoSD or Wan checkpoint (for tests and dry runs; its motion means nothing)",
    )
    tiny.add_argument("directory", help="folder to write the checkpoint into")
    tiny.add_argument("--seed", type=int, default=0, help="seed of the random weights (default 0)")
    tiny.add_argument(
        "--family",
        choices=("modelscope", "wan"),
        default="modelscope",
        help="modelscope: TextToVideoSDPipeline layout (default); wan: WanPipeline layout (flow matching)",
    )
    tiny.set_defaults(func=_make_tiny)

    toy = inner.add_parser(
        "train-toy",
        help="train the toy prior (procedural line drawings, nine motions) on this machine and write it into DIR "
        "(--family wan: in Wan's classes, with the flow objective)",
    )
    toy.add_argument("directory", help="folder to write the checkpoint, its settings, times and loss curve into")
    toy.add_argument(
        "--family",
        choices=("modelscope", "wan"),
        default="modelscope",
        help="modelscope: the shipped toy prior's TextToVideoSD classes (default); wan: Wan's classes, flow matching",
    )
    toy.add_argument("--steps", type=int, default=None, help="UNet training steps (default: the shipped prior's)")
    toy.add_argument(
        "--seed", type=int, default=None, help="seed of the world and the training (default 0, or the --config file's)"
    )
    toy.add_argument(
        "--threads", type=int, default=None, help="torch CPU threads (default torch's; 1 is faster on a busy machine)"
    )
    toy.add_argument(
        "--init",
        default=None,
        metavar="FOLDER",
        help="continue from a folder written by train-toy (its VAE kept) on a fresh world",
    )
    toy.add_argument(
        "--config",
        type=Path,
        default=None,
        metavar="FILE",
        help='JSON of the training settings (TrainConfig\'s fields, or a stage file with them under "config"; '
        "the shipped prior's six are research/toy_stages/stage*.json)",
    )
    toy.set_defaults(func=_train_toy)

    check = inner.add_parser("check", help="load a prior, encode an empty prompt, print a one-line JSON summary")
    check.add_argument(
        "prior",
        nargs="?",
        default=None,
        help=(
            "Hugging Face model id or local diffusers folder "
            "(default: $LIVESKETCH_PRIOR or the paper's ModelScope model)"
        ),
    )
    check.add_argument("--device", default="auto", help="auto, cpu, cuda, cuda:N (default auto)")
    check.add_argument("--dtype", default="auto", choices=("auto", "float16", "bfloat16", "float32"))
    check.set_defaults(func=_check)


def _make_tiny(args: argparse.Namespace) -> int:
    from livesketch.prior import make_tiny

    print(make_tiny(args.directory, seed=args.seed, family=args.family))
    return 0


def _train_toy(args: argparse.Namespace) -> int:
    import torch

    from livesketch.errors import PriorError
    from livesketch.prior.toy.train import TrainConfig, train_toy

    if args.threads is not None:
        torch.set_num_threads(args.threads)
    settings = {}
    if args.config is not None:
        try:
            data = json.loads(args.config.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise PriorError(
                f"cannot read {args.config} as JSON ({type(exc).__name__}); pass a training settings file"
            ) from None
        settings = data.get("config", data) if isinstance(data, dict) else None
        if not isinstance(settings, dict):
            raise PriorError(f"{args.config} holds no JSON object of training settings; pass a TrainConfig file")
    given = {k: v for k, v in (("seed", args.seed), ("steps", args.steps), ("init", args.init)) if v is not None}
    if args.family == "wan":
        from livesketch.prior.toy.train_wan import WanTrainConfig, train_toy_wan

        if args.init is not None or "init" in settings:
            raise PriorError("--init continues a modelscope toy prior; a Wan toy prior is trained from scratch")
        print(train_toy_wan(args.directory, WanTrainConfig.from_dict(settings | given)))
        return 0
    config = TrainConfig.from_dict({k: v for k, v in settings.items() if k != "init"} | given)
    folder = train_toy(args.directory, config)
    print(folder)
    return 0


def _check(args: argparse.Namespace) -> int:
    from livesketch.prior import load_prior
    from livesketch.prior.claims import statements
    from livesketch.vocabulary import declared_vocabulary

    start = time.perf_counter()
    prior = load_prior(args.prior, device=args.device, dtype=args.dtype)
    embedding = prior.encode_prompt("")
    summary = prior.summary() | {
        "text_embedding": list(embedding.cond.shape[1:]),
        "load_s": round(time.perf_counter() - start, 2),
        "measured": statements(prior),
    }
    words = declared_vocabulary(prior)
    if words is not None:
        summary["vocabulary"] = list(words.values())
    print(json.dumps(summary))
    return 0
