import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # test helpers (polygon_cases, ...)


@pytest.fixture(scope="session")
def ctx():
    """The shared renderer's GL context. A second standalone context would become current and
    the renderer's later draws would then run against the wrong context's state (seen as
    non-finite pixels when the suite ran in one process), so the tests use one context."""
    from ltsd.gpu.renderer import default_renderer

    yield default_renderer().ctx


@pytest.fixture(scope="module")
def xdisplay():
    """An Xvfb display for the viewer's window tests (skipped where Xvfb or the viewer extra is missing)."""
    from viewer_helpers import start_xvfb

    yield from start_xvfb()
