# The two set-up commands of the README: `make demo` and `make test`.
# Both install what is missing first (system packages, .venv, the package),
# so each works as written on a fresh Debian machine.
SHELL := /bin/bash
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SYSTEM_PKGS := python3-venv python3-dev libosmesa6 libegl1 libegl-mesa0 libgl1-mesa-dri libglu1-mesa chromium libgtest-dev g++
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
# The package with every extra: dask (--executor dask), bench (psutil), test
# (pytest, ruff). pyrender is vendored (harness/_vendor/pyrender/FORK.md).
# g++ compiles PX4's EKF2 into the package (third_party/, setup.py); libgtest-dev
# builds ECL's own unit tests (tests/ecl/).
EXTRAS := dask,bench,test

.PHONY: demo test install system-deps clean

install: $(STAMP)

system-deps:
	@missing=""; for p in $(SYSTEM_PKGS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing system packages:$$missing"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing; \
	fi

# the compiled EKF2 (setup.py) is rebuilt by the editable install when its sources change.
# Bytecode is compiled at install (pip's default, and compileall for the harness's own modules): where
# PYTHONDONTWRITEBYTECODE is set, as on this project's machines, Python never writes it at import, so
# without it every process compiles every module it imports again (torch alone: 3.1 s against 1.9 s an
# import here), and a fresh clone's `make test` took 884 s of pytest against 400 s once compiled (measured)
ECL_SOURCES := harness/dynamics/_ecl.cpp $(wildcard third_party/px4-ecl/*.h third_party/px4-ecl/EKF/*)

$(STAMP): pyproject.toml setup.py Makefile $(ECL_SOURCES) | system-deps
	@[ -x $(BIN)/python ] || $(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[$(EXTRAS)]'
	$(BIN)/python -m compileall -q harness
	@touch $(STAMP)

demo: system-deps $(STAMP)
	PYOPENGL_PLATFORM=osmesa $(BIN)/harness campaign scenes/campaigns/quick.toml --out reports/quick-$$(date +%Y%m%d-%H%M%S)

# The whole suite, the install test included (a fresh venv, `pip install .`,
# the installed harness from an empty folder: tests/test_install.py), on one
# pytest-xdist worker per core, a test file to a worker at a time, in collection
# order so that the install test starts first (tests/conftest.py); the fifteen slowest tests close the output.
test: system-deps $(STAMP)
	HARNESS_TEST_INSTALL=1 PYOPENGL_PLATFORM=osmesa $(BIN)/python -m pytest -q -n auto --dist loadfile --no-loadscope-reorder --durations=15

clean:
	rm -rf $(VENV) reports/runs
