"""``python -m synth`` runs the ``synth`` command (:func:`synth.cli.main`)."""

from .cli import main

if __name__ == "__main__":  # pragma: no cover - exercised by the command-line tests
    raise SystemExit(main())
