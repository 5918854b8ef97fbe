# sectorpilot: everything runs from a project-local virtual environment.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: sitl demo test venv clean

venv: $(STAMP)

# (Re)install whenever the project's metadata changes.
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

# The main job: simulator + autopilot with the defaults (Ctrl-C stops both).
sitl: $(STAMP)
	$(BIN)/sectorpilot sitl

# The paper's reference flight flown over MAVLink from the ground (SITL on free ports).
demo: $(STAMP)
	$(BIN)/python -m gcs_tools.demo

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest

clean:
	rm -rf $(VENV) build *.egg-info
