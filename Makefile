# Quick start: `make walk` and `make test`. Both create .venv when missing.
#
# The Python of the virtual environment (docs/versions.md): PYTHON if given
# (`make test PYTHON=python3.12`), else the newest of python3.13, python3.12,
# python3.11 that runs (a pyenv shim of a version that is not selected does
# not run), else python3 if it is 3.11 or newer. An existing $(VENV) is kept
# with the Python that made it; to test another Python give another VENV too
# (`make test PYTHON=python3.12 VENV=.venv-py312`). CONSTRAINTS=file installs
# the exact versions of a constraints file (constraints/, what CI tested).
VENV ?= .venv
CONSTRAINTS ?=
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: walk test fourlink model gains diagram avoid bench atlas figures clean check-python constraints

# "3.12" for interpreter $(1), empty when it does not run.
python_version = $(shell $(1) -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null)
# "yes" when interpreter $(1) runs and is Python 3.11 or newer.
python_ok = $(shell $(1) -c 'import sys; sys.exit(sys.version_info < (3, 11))' >/dev/null 2>&1 && echo yes)
# The interpreter that makes a new $(VENV) (expanded only then).
new_venv_python = $(or $(PYTHON),$(firstword $(foreach p,python3.13 python3.12 python3.11 python3,$(if $(call python_ok,$(p)),$(p)))),$(error error: no Python 3.11 or newer on the PATH (tried python3.13, python3.12, python3.11, python3); install one or give PYTHON=/path/to/python3.x))

# Checks before any set-up, one error line each: a PYTHON that does not run
# or is older than 3.11; an existing $(VENV) whose Python no longer runs; an
# existing $(VENV) of another Python version than a given PYTHON.
check-python:
	$(if $(PYTHON),$(if $(call python_ok,$(PYTHON)),,$(error error: PYTHON=$(PYTHON) $(if $(call python_version,$(PYTHON)),is Python $(call python_version,$(PYTHON)); vls-drm needs 3.11 or newer,does not run (not installed, or a pyenv shim of a version not selected)))))
	$(if $(wildcard $(BIN)/python),$(if $(call python_ok,$(BIN)/python),,$(error error: $(VENV) has no working Python 3.11 or newer ($(BIN)/python); remove $(VENV) and run make again)))
	$(if $(and $(PYTHON),$(wildcard $(BIN)/python)),$(if $(filter $(call python_version,$(PYTHON)),$(call python_version,$(BIN)/python)),,$(error error: $(VENV) is Python $(call python_version,$(BIN)/python) but PYTHON=$(PYTHON) is Python $(call python_version,$(PYTHON)); give another VENV (e.g. VENV=.venv-py$(subst .,,$(call python_version,$(PYTHON)))) or remove $(VENV))))
	@:

$(STAMP): pyproject.toml $(CONSTRAINTS) | check-python
	$(if $(wildcard $(BIN)/python),,$(new_venv_python) -m venv $(VENV))
	$(BIN)/python -m pip install --quiet --upgrade pip
	@# -W: setuptools' notice about editable installs (a warning box on every fresh set-up)
	$(BIN)/python -W 'ignore:Editable installation:UserWarning' -m pip install --quiet -e '.[test]' $(if $(CONSTRAINTS),-c $(CONSTRAINTS))
	@touch $(STAMP)

# Record the exact versions installed in $(VENV) as its pair's constraints
# file, constraints/pyXY-drakeV.txt (after `make test` has passed there).
constraints: $(STAMP)
	@mkdir -p constraints
	@file=constraints/py$$($(BIN)/python -c 'import sys; print("%d%d" % sys.version_info[:2])')-drake$$($(BIN)/python -c 'from importlib.metadata import version; print(version("drake"))').txt; \
	{ echo "# The exact versions CI tested on Python $$($(BIN)/python -c 'import platform; print(platform.python_version())') with Drake $$($(BIN)/python -c 'from importlib.metadata import version; print(version("drake"))') (pip freeze --exclude-editable"; \
	  echo "# of the test environment, $$(date -u +%Y-%m-%d)). Use: pip install -c $$file -e '.[test]'"; \
	  echo "# or make test CONSTRAINTS=$$file (docs/versions.md)."; \
	  $(BIN)/python -m pip freeze --exclude-editable; } > $$file.tmp && mv $$file.tmp $$file && echo "wrote $$file"

# The main job: the default scenario for 15 s, results in out/walk.
walk: $(STAMP)
	$(BIN)/vls-walk --duration 15 --out out/walk --force

# The whole test suite.
test: $(STAMP)
	$(BIN)/python -m pytest -q

fourlink: $(STAMP)
	$(BIN)/vls-fourlink --out out/fourlink --force

model: $(STAMP)
	$(BIN)/vls-model --out out/model --force

# The default walker at the paper's three gains, Kz = 1100 / 950 / 900 (vls-gains --base default;
# docs/drm.md); the old walker's: vls-gains --scenarios high_gain,middle_gain,low_gain.
gains: $(STAMP)
	$(BIN)/vls-gains --duration 15 --out out/gains --force

diagram: $(STAMP)
	$(BIN)/vls-diagram --scenario default --out out/diagram --force

# Link 2 avoids an obstacle in the hand task's null space (docs/avoidance.md).
avoid: $(STAMP)
	$(BIN)/vls-avoid --out out/avoid --force

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_drm.py
	$(BIN)/python benchmarks/bench_walk.py
	$(BIN)/python benchmarks/bench_monitor.py
	$(BIN)/python benchmarks/bench_sweep.py

# The gait atlas of the old default walker (docs/sweep.md): the five studies' full grids, 15 s runs,
# on high_gain (compensated, the default until 18 December 2026, without the DRM monitor, which
# only observes).
atlas: $(STAMP)
	$(BIN)/vls-sweep --base high_gain --study gains --duration 15 --out out/atlas/gains --force
	$(BIN)/vls-sweep --base high_gain --study camera --duration 15 --out out/atlas/camera --force
	$(BIN)/vls-sweep --base high_gain --study push --duration 15 --out out/atlas/push --force
	$(BIN)/vls-sweep --base high_gain --study terrain --duration 15 --out out/atlas/terrain --force
	$(BIN)/vls-sweep --base high_gain --study payload --duration 15 --out out/atlas/payload --force
	$(BIN)/vls-sweep --base high_gain --study feedforward --duration 15 --out out/atlas/feedforward --force

# The README's gallery: run every program and copy its figures to docs/figures.
figures: walk fourlink model gains diagram avoid
	mkdir -p docs/figures/fourlink docs/figures/model docs/figures/walk docs/figures/gains docs/figures/diagram docs/figures/avoid
	cp out/fourlink/*.png docs/figures/fourlink/
	cp out/model/*.png docs/figures/model/
	cp out/walk/*.png docs/figures/walk/
	-$(BIN)/python tests/headless_chromium.py out/walk/walk.html 7.5 docs/figures/walk/walk_html.png
	cp out/gains/*.png docs/figures/gains/
	cp out/avoid/*.png docs/figures/avoid/
	-cp out/diagram/diagram.svg docs/figures/diagram/

clean:
	rm -rf out
