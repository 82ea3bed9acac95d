"""Run the livesketch web app: ``python app.py [--prior ID|PATH|toy] [--host H] [--port P] [--results-dir DIR]
[--ray auto|ADDRESS] [--public-url URL]``.

The same as ``python -m livesketch.webapp`` (livesketch/webapp/launch.py), plus what a Hugging
Face Space needs first: on ZeroGPU, ``spaces`` imported before torch touches CUDA.
"""

from __future__ import annotations

import os

if os.environ.get("SPACES_ZERO_GPU"):  # a ZeroGPU Space: spaces must be imported before torch touches CUDA
    import spaces  # noqa: F401

from livesketch.webapp.launch import GRACEFUL_S, main, parse_args  # noqa: E402,F401

if __name__ == "__main__":
    main()
