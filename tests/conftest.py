import os

import numpy as np
import pytest
from hypothesis import settings

# property tests draw the same examples on every run (fixed seeds, as all statistical tests here)
settings.register_profile("tanglenet", derandomize=True)
settings.load_profile("tanglenet")

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def rng():
    return np.random.default_rng(np.random.SeedSequence(20251213))
