"""What ``synth.cli`` and ``synth.reproduce`` share: exit codes, the one-line error, the progress switch.

Kept apart so that ``reproduce`` does not import ``cli`` (which dispatches to it).

Examples
--------
>>> EXIT_OK, EXIT_INPUT, EXIT_FAILED
(0, 1, 2)
"""

from __future__ import annotations

import sys
from typing import Any

__all__ = ["EXIT_OK", "EXIT_INPUT", "EXIT_FAILED", "EXIT_USAGE", "EXIT_INTERNAL", "EXIT_INTERRUPTED"]

EXIT_OK, EXIT_INPUT, EXIT_FAILED, EXIT_USAGE, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 64, 70, 130


def _err(msg: Any) -> None:
    print("synth: error: " + " ".join(str(msg).split("\n")), file=sys.stderr)


def _progress(args) -> bool:
    """Progress unless ``--no-progress`` or ``--json`` (a bar on a terminal, else one line per step)."""
    return not getattr(args, "no_progress", False) and not getattr(args, "json", False)
