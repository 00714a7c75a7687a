# The two commands of the README, each doing all of its own set-up:
#   make run    the virtual etch experiment with the paper's parameters
#   make test   the test suite
# and the documentation site: make docs (docs/_build/html, warnings are errors)
# Set-up: a virtualenv in .venv with condperc and every extra installed, and
# Debian's ngspice (the second circuit backend) and SuiteSparse (for the
# optional CHOLMOD solver) with a single-threaded OpenBLAS as the system BLAS
# it calls (Debian's default, the reference BLAS, makes CHOLMOD's supernodal
# factorisations of large arrays 1.5x slower), installed with apt-get when running as root,
# otherwise named in one line.  If scikit-sparse does not build, condperc is
# installed without it (one line says so) and the CHOLMOD tests are skipped.
# Last, the mechanics' numba kernels are compiled into numba's cache (about
# 40 s, once), so that neither the first etch nor each test worker pays it.

PYTHON ?= python3
VENV   ?= .venv
OUT    ?= out
APT_PACKAGES = ngspice libngspice0-dev libsuitesparse-dev libopenblas0-serial chromium-headless-shell

.PHONY: run test docs setup system-packages clean

# The paper's constants and its 20 x 20 array with sliding contacts (the
# default model).  Few runs span within the paper's window t <= 13 (3 of
# the first 20), so the etch goes on to t = 20, where P_span has risen and
# G(t) with it.
RUNS    ?= 50
WORKERS ?= 2
T_MAX   ?= 20

run: setup
	$(VENV)/bin/condperc run --preset paper --set t_max=$(T_MAX) --runs $(RUNS) --workers $(WORKERS) --rng 1 --out $(OUT)

test: setup
	$(VENV)/bin/ruff check condperc tests benchmarks examples
	$(VENV)/bin/python -m pytest -n auto

# Sphinx with warnings as errors; the API pages are generated from the docstrings
docs: setup
	rm -rf docs/generated
	$(VENV)/bin/python -m sphinx -W --keep-going -q -b html docs docs/_build/html

setup: system-packages $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 10) else "condperc needs Python >= 3.10, found " + sys.version.split()[0])'
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade "pip>=23,<27"
	$(VENV)/bin/python -m pip install --quiet -e ".[all,cholmod]" 2>/dev/null || { \
	  echo "condperc: scikit-sparse (CHOLMOD) did not build; installing without it"; \
	  $(VENV)/bin/python -m pip install --quiet -e ".[all]"; }
	$(VENV)/bin/python -m condperc.mechanics._warmup
	@touch $@

system-packages:
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -z "$$missing" ]; then exit 0; fi; \
	if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  echo "installing Debian packages:$$missing"; \
	  DEBIAN_FRONTEND=noninteractive apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing >/dev/null; \
	else \
	  echo "condperc: the ngspice backend and CHOLMOD need Debian packages:$$missing (sudo apt-get install$$missing); continuing without them"; \
	fi

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache docs/_build docs/generated
