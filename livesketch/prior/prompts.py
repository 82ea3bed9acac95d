"""How much of a prompt the text encoder reads: CLIP's encoders take 77 tokens, start and end included
(Wan's umT5 512, the end token included).

A longer prompt is cut by the tokenizer without a word; this module says where, so the CLI and the
page can tell the user which words the animation actually follows.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PromptRead:
    """A prompt as the text encoder reads it.

    Attributes:
        tokens: tokens the whole prompt takes, the start and end tokens included.
        max_tokens: what the encoder reads (the tokenizer's ``model_max_length``).
        used: the words read, decoded back from the tokens kept (the tokenizer's spelling).
    """

    tokens: int
    max_tokens: int
    used: str

    @property
    def cut(self) -> bool:
        """Whether part of the prompt is not read."""
        return self.tokens > self.max_tokens

    def notice(self) -> str:
        """One line for the user about a cut prompt."""
        return (
            f"The prompt is {self.tokens} tokens and the text encoder reads {self.max_tokens}, "
            f'so the animation follows only: "{self.used}"'
        )


def read_prompt(tokenizer, prompt: str, max_tokens: int | None = None) -> PromptRead:
    """What ``tokenizer`` (a transformers CLIP or T5 tokenizer) keeps of ``prompt`` when the encoder
    reads ``max_tokens`` tokens (None: the tokenizer's ``model_max_length``)."""
    ids = tokenizer(prompt, truncation=False, verbose=False).input_ids
    limit = int(max_tokens if max_tokens is not None else tokenizer.model_max_length)
    kept = ids if len(ids) <= limit else ids[: limit - 1]  # a cut keeps room for the end token
    return PromptRead(tokens=len(ids), max_tokens=limit, used=tokenizer.decode(kept, skip_special_tokens=True).strip())
