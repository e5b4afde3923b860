"""Command-line interface: one module per ``usvplan`` command, joined in :mod:`.main`."""
