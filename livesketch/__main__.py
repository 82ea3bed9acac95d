"""``python -m livesketch`` runs the CLI."""

import sys

from livesketch.cli import main

sys.exit(main())
