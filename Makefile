# Two commands do all the set-up on a fresh machine:
#   make demo   - virtual environment + tanglenet with all extras, then the main job on its defaults
#   make test   - the same set-up, then the default test suite (under ~10 min on 2 cores)
#   make docs   - the same set-up, then the documentation site with every tutorial executed
#                 (warnings are errors) into docs/_build/html
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

.PHONY: install demo test test-slow bench docs gallery clean clean-cache

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[all]"
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/tanglenet reproduce --quick --out out/reproduce

test: $(STAMP)
	$(PY) -m pytest -n 2 -q

test-slow: $(STAMP)
	$(PY) -m pytest -m slow -q

docs: $(STAMP)
	$(PY) -m sphinx -W --keep-going -q -b html docs docs/_build/html

bench: $(STAMP)
	$(PY) -m pip install --quiet -e ".[bench]"
	$(PY) benchmarks/bench_engine.py

# the paper's sizes (hours: docs/reproduce.md; resumable - rerun after a stop), then copied into the docs
gallery: $(STAMP)
	$(VENV)/bin/tanglenet reproduce --full --out out/full
	$(PY) -m tanglenet.study.gallery out/full docs/reference-gallery

# everything built, the virtual environment included (the next make reinstalls it)
clean: clean-cache
	rm -rf $(VENV) build *.egg-info src/*.egg-info .pytest_cache docs/_build docs/jupyter_execute

# numba's on-disk kernel caches only (stale after editing a kernel that others inline: docs/engine.md)
clean-cache:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
