# Set-up and the two main commands. `make demo` runs the main job, `make test` the whole test suite;
# both create .venv and install the pinned dependencies first.
PY ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: demo test lint setup clean

$(STAMP): requirements.txt requirements-dev.txt requirements-train.txt requirements-ros.txt setup.py \
		lwl2_ros/core/native/lwl2_native.cpp
	$(PY) -m venv $(VENV)
	$(VENV)/bin/pip install -q --upgrade pip
	$(VENV)/bin/pip install -q -r requirements-dev.txt
	$(VENV)/bin/pip install -q --no-deps --no-build-isolation -e .  # compiles lwl2_ros/core/_native (~4 min)
	touch $(STAMP)

setup: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/lwl2 demo

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/python -m pytest -q test

lint: $(STAMP)
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) build *.egg-info lwl2_ros/core/_native*.so
