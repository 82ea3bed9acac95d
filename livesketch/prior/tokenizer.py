"""A tiny byte-level BPE vocabulary in CLIP's format, learnt here from a built-in word list.

The tiny checkpoint needs a tokenizer that ``CLIPTokenizer.from_pretrained`` reads exactly like the
real one (``vocab.json`` + ``merges.txt``), without shipping or downloading CLIP's 49k vocabulary.
Layout follows CLIP: the 256 byte symbols, the same with the end-of-word marker ``</w>``, the learnt
merges, then ``<|startoftext|>`` and ``<|endoftext|>``.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

BOS = "<|startoftext|>"
EOS = "<|endoftext|>"
END_OF_WORD = "</w>"
MAX_LENGTH = 77

# Words typical of sketch-animation prompts: the merges only have to be plausible, not good.
_CORPUS = (
    "the a an of and in on with is its his her their to from at by as while into over under "
    "dancing dances walking walks running runs flying flies jumping jumps swimming swims waving "
    "waves spinning spins swaying sways rotating rotates galloping gallops flapping wings tail "
    "cat dog horse bird fish butterfly dolphin giraffe ballerina surfer man woman person boy girl "
    "flower tree leaf leaves wind candle flame boat wave sea water sky clouds smoke sketch animation "
    "gently slowly quickly happily gracefully back forth up down around left right"
).split()


def bytes_to_unicode() -> dict[int, str]:
    """GPT-2/CLIP's reversible map from bytes to printable characters (what ByteLevel uses)."""
    printable = (
        list(range(ord("!"), ord("~") + 1))
        + list(range(ord("\N{INVERTED EXCLAMATION MARK}"), ord("\N{NOT SIGN}") + 1))
        + list(range(ord("\N{REGISTERED SIGN}"), ord("\N{LATIN SMALL LETTER Y WITH DIAERESIS}") + 1))
    )
    mapping = {b: chr(b) for b in printable}
    shifted = 0
    for b in range(256):
        if b not in mapping:
            mapping[b] = chr(256 + shifted)
            shifted += 1
    return mapping


def learn_merges(words: list[str], num_merges: int) -> list[tuple[str, str]]:
    """Greedy BPE: repeatedly merge the most frequent adjacent symbol pair (ties: first seen)."""
    byte_map = bytes_to_unicode()
    words_as_symbols = Counter()
    for word in words:
        symbols = [byte_map[b] for b in word.encode("utf-8")]
        symbols[-1] += END_OF_WORD
        words_as_symbols[tuple(symbols)] += 1
    merges: list[tuple[str, str]] = []
    for _ in range(num_merges):
        pairs: Counter = Counter()
        for symbols, count in words_as_symbols.items():
            for pair in zip(symbols, symbols[1:]):
                pairs[pair] += count
        if not pairs:
            break
        best = max(pairs, key=pairs.__getitem__)
        merges.append(best)
        merged = Counter()
        for symbols, count in words_as_symbols.items():
            out, i = [], 0
            while i < len(symbols):
                if i + 1 < len(symbols) and (symbols[i], symbols[i + 1]) == best:
                    out.append(symbols[i] + symbols[i + 1])
                    i += 2
                else:
                    out.append(symbols[i])
                    i += 1
            merged[tuple(out)] += count
        words_as_symbols = merged
    return merges


def write_tiny_tokenizer(
    directory: str | Path, num_merges: int = 200, corpus: tuple[str, ...] | list[str] = _CORPUS
) -> int:
    """Write ``vocab.json``, ``merges.txt`` and ``tokenizer_config.json``; return the vocab size.

    The merges are learnt from ``corpus`` (a word list; default: typical sketch-animation words).
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    symbols = list(bytes_to_unicode().values())
    merges = learn_merges(list(corpus), num_merges)
    tokens = symbols + [s + END_OF_WORD for s in symbols] + ["".join(m) for m in merges] + [BOS, EOS]
    vocab = {token: index for index, token in enumerate(dict.fromkeys(tokens))}
    (directory / "vocab.json").write_text(json.dumps(vocab, ensure_ascii=False), encoding="utf-8")
    lines = ["#version: 0.2"] + [f"{a} {b}" for a, b in merges]
    (directory / "merges.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
    config = {
        "tokenizer_class": "CLIPTokenizer",
        "model_max_length": MAX_LENGTH,
        "bos_token": BOS,
        "eos_token": EOS,
        "unk_token": EOS,
        "pad_token": EOS,
        "do_lower_case": True,
    }
    (directory / "tokenizer_config.json").write_text(json.dumps(config, indent=2) + "\n", encoding="utf-8")
    return len(vocab)
