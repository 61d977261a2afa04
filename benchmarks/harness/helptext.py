"""Command-line help from docstrings: the reST markup taken out, the layout kept.

The studies and ``auv-bench`` use their module docstrings as ``--help`` descriptions; those
are written for Sphinx (````code````, ``:func:`name```). :class:`PlainHelpFormatter` prints
them as plain text.
"""

from __future__ import annotations

import argparse
import re

__all__ = ["PlainHelpFormatter", "plain"]

_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")  # :func:`x`, :mod:`~a.b` -> x, a.b
_LITERAL_MARKER = re.compile(r"::$", re.M)  # "Usage::" opens a literal block


def plain(text: str) -> str:
    """``text`` without reST roles and double backticks (``x`` -> x, :func:`f` -> f), a
    literal block's marker read as docutils prints it (``Usage::`` -> Usage:)."""
    return _LITERAL_MARKER.sub(":", _ROLE.sub(r"\1", text).replace("``", ""))


class PlainHelpFormatter(argparse.RawDescriptionHelpFormatter):
    """:class:`argparse.RawDescriptionHelpFormatter` (the description's line breaks kept)
    printing reST-marked docstrings as plain text (:func:`plain`)."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        return super()._fill_text(plain(text), width, indent)
