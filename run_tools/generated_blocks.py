"""Generated blocks in a document: the text between a begin and an end marker (HTML
comments in Markdown), rewritten from the code or the results so it cannot drift."""

from __future__ import annotations


def replace_block(text: str, begin: str, end: str, body: str) -> str:
    """``text`` with what lies between the markers ``begin`` and ``end`` replaced by ``body``
    (on lines of its own; the markers stay). ValueError when a marker is missing or the
    end comes before the begin."""
    start, stop = text.find(begin), text.find(end)
    if start < 0 or stop < start:
        raise ValueError(f"no generated block between the markers {begin!r} and {end!r}")
    return text[: start + len(begin)] + "\n" + body + "\n" + text[stop:]
