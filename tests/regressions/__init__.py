"""Reproducers of past disagreements, replayed by a test."""
