"""Where the tests' data lives, for test files at any depth under tests/."""

from pathlib import Path

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent
DOCS = REPO / "docs"
BAD_SCENES = TESTS / "bad_scenes"
