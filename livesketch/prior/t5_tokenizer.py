"""A tiny unigram vocabulary in the T5 tokenizer's format, built here from the built-in word list.

The tiny Wan checkpoint needs a tokenizer that ``AutoTokenizer.from_pretrained`` reads the way it
reads Wan's umT5 one (a ``tokenizer.json`` of a unigram model, ``tokenizer_config.json`` naming
``T5Tokenizer``), without shipping or downloading umT5's 256k pieces. Layout follows T5: ``<pad>``
(id 0), ``</s>`` (1, appended to every sequence), ``<unk>`` (2), then whole words with the
word-start marker ``▁`` (preferred: a higher log-probability), the bare marker and the printable
ASCII characters, so any ASCII prompt is spelt without ``<unk>``.
"""

from __future__ import annotations

import json
import string
from pathlib import Path

from livesketch.prior.tokenizer import _CORPUS

PAD, EOS, UNK = "<pad>", "</s>", "<unk>"
WORD_START = "\N{LOWER ONE EIGHTH BLOCK}"
#: Wan's pipeline reads 512 tokens of a prompt
MAX_LENGTH = 512
#: unigram log-probabilities: a whole word beats spelling it out
WORD_SCORE, MARK_SCORE, CHAR_SCORE = -2.0, -4.0, -6.0


def write_tiny_t5_tokenizer(directory: str | Path, corpus: tuple[str, ...] | list[str] = _CORPUS) -> int:
    """Write ``tokenizer.json`` and ``tokenizer_config.json`` into ``directory``; return the vocab size."""
    from tokenizers import Tokenizer, decoders, models, pre_tokenizers, processors

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    pieces = [(PAD, 0.0), (EOS, 0.0), (UNK, 0.0)]
    pieces += [(WORD_START + word, WORD_SCORE) for word in dict.fromkeys(corpus)]
    pieces += [(WORD_START, MARK_SCORE)]
    pieces += [(c, CHAR_SCORE) for c in string.printable if not c.isspace()]
    tokenizer = Tokenizer(models.Unigram(pieces, unk_id=2, byte_fallback=False))
    tokenizer.pre_tokenizer = pre_tokenizers.Metaspace(replacement=WORD_START, prepend_scheme="always")
    tokenizer.decoder = decoders.Metaspace(replacement=WORD_START, prepend_scheme="always")
    tokenizer.post_processor = processors.TemplateProcessing(
        single=f"$A {EOS}", pair=f"$A {EOS} $B {EOS}", special_tokens=[(EOS, 1)]
    )
    tokenizer.save(str(directory / "tokenizer.json"))
    config = {
        "tokenizer_class": "T5Tokenizer",
        "model_max_length": MAX_LENGTH,
        "pad_token": PAD,
        "eos_token": EOS,
        "unk_token": UNK,
        "extra_ids": 0,
    }
    (directory / "tokenizer_config.json").write_text(json.dumps(config, indent=2) + "\n", encoding="utf-8")
    return len(pieces)
