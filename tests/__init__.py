"""The test suite (pytest); helpers shared with experiments/ are imported as ``tests.NAME``."""
