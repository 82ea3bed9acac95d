"""Prompts longer than the text encoder reads (77 CLIP tokens) run on what it reads, and say so
(the CLI's note: test_cli_animate.py; the page's: test_app_page_access.py)."""

from __future__ import annotations

from pathlib import Path

from transformers import CLIPTokenizer

import livesketch
from livesketch.prior.prompts import read_prompt

TOY_TOKENIZER = Path(livesketch.__file__).parent / "prior" / "toy" / "weights" / "tokenizer"
LONG = "A cat moving to the left, " + "slowly and gently along the ground while its tail waves, " * 6 + "then it jumps."


def test_read_prompt_counts_tokens_and_keeps_what_the_encoder_reads():
    tokenizer = CLIPTokenizer.from_pretrained(TOY_TOKENIZER)
    short = read_prompt(tokenizer, "A cat moving to the left.")
    assert not short.cut and short.max_tokens == 77 and short.used == "a cat moving to the left ."
    long = read_prompt(tokenizer, LONG)
    assert long.cut and long.tokens > 77
    kept = tokenizer(LONG, truncation=True, max_length=77).input_ids  # exactly what the encoder is fed
    assert long.used == tokenizer.decode(kept, skip_special_tokens=True).strip()
    assert long.used.startswith("a cat moving to the left") and "jumps" not in long.used
    assert f"{long.tokens} tokens" in long.notice() and "reads 77" in long.notice()
