"""Property-based fuzz of the table and manifest loaders (issue 17): random bytes, random columns and
random values either load or raise ``ValueError`` (one line at the CLI, exit 2) - never another
exception, which the CLI would report as an internal error."""

import json
import string

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tanglenet.dem.config import DemConfig, load_config
from tanglenet.experiment.weights import summarize_weights
from tanglenet.geometry import validate_configuration
from tanglenet.io import read_configuration, read_edges, read_manifest, read_table

FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

COLUMNS = ["x", "y", "z", "nx", "ny", "nz", "r", "i", "j", "trial", "theta_deg", "t_s", "mass_g",
           "particle_mass_g", "n_particles", "junk"]
VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**12, 10**12),
                   st.text(string.printable, max_size=6), st.booleans(), st.none())


def _only_value_errors(fn, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except ValueError:
        return None


@FUZZ
@given(data=st.binary(max_size=400), suffix=st.sampled_from([".csv", ".parquet", ".txt"]))
def test_random_bytes_never_crash_the_table_loaders(tmp_path, data, suffix):
    path = tmp_path / f"t{suffix}"
    path.write_bytes(data)
    for loader in (read_table, read_configuration, read_edges):
        _only_value_errors(loader, path)


@FUZZ
@given(cols=st.lists(st.sampled_from(COLUMNS), min_size=1, max_size=8, unique=True),
       rows=st.integers(0, 5), data=st.data())
def test_random_columns_and_values_never_crash_the_loaders(tmp_path, cols, rows, data):
    frame = pd.DataFrame({c: [data.draw(VALUES) for _ in range(rows)] for c in cols})
    path = tmp_path / "t.csv"
    frame.to_csv(path, index=False)
    loaded = _only_value_errors(read_configuration, path)
    if loaded is not None:
        _only_value_errors(validate_configuration, *loaded)
    _only_value_errors(read_edges, path)
    _only_value_errors(summarize_weights, path)


@FUZZ
@given(data=st.one_of(st.binary(max_size=200),
                      st.recursive(VALUES, lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=5), c,
                                                                                               max_size=3),
                                   max_leaves=8).map(lambda v: json.dumps(v).encode())))
def test_random_manifests_and_dem_configs_are_value_errors(tmp_path, data):
    (tmp_path / "manifest.json").write_bytes(data)
    man = _only_value_errors(read_manifest, tmp_path)
    assert man is None or isinstance(man, dict)
    conf = tmp_path / "c.json"
    conf.write_bytes(data)
    d = _only_value_errors(load_config, conf)
    if d is not None:
        _only_value_errors(DemConfig.from_dict, d)


@pytest.mark.parametrize("name, value", [("n", "10"), ("theta", None), ("times", "0,1"), ("times", [0, "a"]),
                                         ("restitution", "0.5"), ("dump", "yes"), ("spawn_key", 3),
                                         ("pour_volume_fraction", [0.05]), ("threads", 1.5)])
def test_wrong_types_in_a_dem_config_name_the_parameter(name, value):
    with pytest.raises(ValueError, match=f"DEM parameter {name} = "):
        DemConfig.from_dict({name: value})


def test_a_valid_config_still_loads():
    cfg = DemConfig.from_dict({"n": 10, "theta": 46, "times": [0, 1], "restitution": 0.5, "dump": False})
    assert cfg.n == 10 and cfg.times == (0.0, 1.0) and np.isclose(cfg.theta, 46.0)
