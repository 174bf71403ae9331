"""The argument parser of the ``chemotaxis`` command line and its sub-commands: a usage
error is one line and exit status 2, like every other bad input, and a bounded number is
refused naming its option and its allowed range.  Knows nothing of what the commands do."""

from __future__ import annotations

import argparse
import math


class Parser(argparse.ArgumentParser):
    """Usage errors as one line and exit status 2, like every other bad input."""

    def error(self, message):
        self.exit(2, f"{self.prog}: bad input: {message} (see {self.prog} --help)\n")


def bounded(kind, test, allowed: str):
    """An argparse ``type``: ``kind(text)`` when it passes ``test``, else a refusal that
    gives the text and ``allowed`` (argparse names the option)."""
    def convert(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"got {text!r}, allowed {allowed}") from None
        if isinstance(value, float) and not math.isfinite(value) or not test(value):
            raise argparse.ArgumentTypeError(f"got {text!r}, allowed {allowed}")
        return value
    return convert


#: a span of time > 0 (T0), a time >= 0 (T0), a count >= 1
SPAN = bounded(float, lambda x: x > 0, "a time > 0 (T0)")
TIME = bounded(float, lambda x: x >= 0, "a time >= 0 (T0)")
COUNT = bounded(int, lambda n: n >= 1, "an integer >= 1")
