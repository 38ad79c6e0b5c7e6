import pytest

import skidsteer as ss


@pytest.fixture(scope="session")
def p3at():
    return ss.pioneer3at()
