# Set-up and the two main commands. `make demo` runs the main job, `make test` the whole test suite;
# both create .venv and install the locked dependencies (requirements.lock, hashes checked) first.
PY ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
# `make lock` regenerates requirements.lock from the requirements*.txt pins with pip-tools, in a throwaway venv.
LOCKTOOL ?= /tmp/locktool
PIP_TOOLS := pip-tools==7.6.2
# The installer itself: no requirements*.txt names it, so `make lock` adds its pin on stdin (`via -r -` in the lock).
LOCK_PIP := pip==26.3.1

.PHONY: demo test lint setup lock clean

$(STAMP): requirements.lock setup.py lwl2_ros/core/native/lwl2_native.cpp
	$(PY) -m venv $(VENV)
	sed -n '/^pip==/,/^ *# via/p' requirements.lock > $(VENV)/pip.lock  # the installer first: the lock's pip entry
	$(VENV)/bin/pip install -q --require-hashes --no-deps -r $(VENV)/pip.lock
	$(VENV)/bin/pip install -q --require-hashes -r requirements.lock  # only what the lock names, hashes checked
	$(VENV)/bin/pip install -q --no-deps --no-build-isolation -e .  # compiles lwl2_ros/core/_native (~4 min)
	touch $(STAMP)

setup: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/lwl2 demo

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy lwl2_ros/core lwl2_ros/nodes
	$(VENV)/bin/python -m pytest -q test

lint: $(STAMP)
	$(VENV)/bin/ruff check .

lock:  # after editing a pin in requirements*.txt; needs the package index (~5 min cold, ~30 s with a warm cache)
	test -x $(LOCKTOOL)/bin/pip-compile || $(PY) -m venv $(LOCKTOOL)
	$(LOCKTOOL)/bin/pip install -q $(PIP_TOOLS)
	echo "$(LOCK_PIP)" | CUSTOM_COMPILE_COMMAND="make lock" $(LOCKTOOL)/bin/pip-compile --quiet --generate-hashes \
		--allow-unsafe --strip-extras --no-emit-index-url --no-emit-find-links --no-emit-trusted-host \
		--output-file requirements.lock requirements-dev.txt -

clean:
	rm -rf $(VENV) build *.egg-info lwl2_ros/core/_native*.so
