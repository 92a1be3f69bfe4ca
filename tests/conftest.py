import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # test helpers (polygon_cases, ...)


@pytest.fixture(scope="session")
def ctx():
    from ltsd.gl import create_context

    c = create_context()
    yield c
    c.release()
