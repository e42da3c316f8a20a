"""The experiments: one module per study, composing ``dmpplus`` and ``sim`` (figures, recordings, CLIs)."""

import runio as _runio

_runio.quiet_interrupt_during_startup()  # Ctrl-C while `python -m experiments.X` imports: one line, exit 130
