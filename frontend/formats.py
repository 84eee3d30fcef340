"""Input formats by file name: the one table a new model format is added to."""

from __future__ import annotations

from pathlib import Path

FORMATS = {".prism": "prism", ".nm": "prism", ".pm": "prism", ".pomdp": "cassandra",
           ".drn": "drn"}
"""Suffix (any case) -> format; every other name is the PPS text format of the ICRA 2015
tool."""

PRISM_SUFFIXES = tuple(suffix for suffix, name in FORMATS.items() if name == "prism")


def format_of(path: str) -> str:
    """"prism", "cassandra", "drn" or "pps" for the model file ``path``."""
    return FORMATS.get(Path(path).suffix.lower(), "pps")
