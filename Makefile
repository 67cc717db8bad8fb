# The README's two commands: `make demo` and `make test`. Each creates .venv if missing and
# installs planner into it (editable) before running.
#
# The install uses --no-build-isolation: the build requirements of pyproject.toml (the exact
# pin/casadi/cmeel wheels the bridge compiles against) are installed into .venv first, so the
# build directory (build/) stays valid and a change to the C++ recompiles only what changed.
# `pip install .` with the default build isolation works as well (it is just slower to repeat).

PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.planner-installed
BRIDGE := planner/_bridge/CMakeLists.txt $(wildcard planner/_bridge/src/*.cpp planner/_bridge/src/*.hpp)
BUILD_REQUIRES = $(shell $(PY) -c 'import tomllib; print(" ".join(repr(r) for r in tomllib.load(open("pyproject.toml", "rb"))["build-system"]["requires"]))')

.PHONY: demo test test-fast bench lint format clean install browser

# The same numbers on every x86-64 machine: on a CPU with AVX-512, numpy (2.x) computes exp, log,
# log1p and others with Intel's SVML, whose results differ from glibc's in the last bit for about
# 5 % of arguments (np.exp on 1e5 uniform draws: 4695 differ). The planner's guesses pass through
# them, and IPOPT takes a last-bit difference down another path: the zoo's acrobot_unit planned
# T* = 4.2546 s with SVML and 4.0681 s without. Every target here runs with numpy's AVX-512
# dispatch off (its AVX2 paths, those of every machine without AVX-512); the user's own setting
# of the variable wins. tests/test_reproducible.py checks that it holds.
NPY_DISABLE_CPU_FEATURES ?= X86_V4 AVX512_ICL AVX512_SPR AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL
export NPY_DISABLE_CPU_FEATURES

install: $(STAMP)

$(PY):
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(PY) pyproject.toml $(BRIDGE)
	$(PY) -m pip install --quiet $(BUILD_REQUIRES)
	$(PY) -m pip install --no-build-isolation -e ".[test]"
	touch $(STAMP)

# The flagship job: the time-optimal swing-up of Spong's Acrobot, written to results/ (with
# animation.html), and its GIF, the one on the README's first screen (docs/spong_swing_up.gif).
demo: $(STAMP)
	$(VENV)/bin/planner robots --check
	$(VENV)/bin/planner solve problems/spong_acrobot_min_time.yaml --out results/spong_acrobot_min_time
	$(VENV)/bin/planner show results/spong_acrobot_min_time --gif
	mkdir -p docs && cp results/spong_acrobot_min_time/animation.gif docs/spong_swing_up.gif

# Tests run on every core (pytest-xdist, --dist loadgroup: a group's tests stay on one worker, so
# its fixtures are computed once; groups are modules, the zoo's robots and test_swing_up's
# problems, handed out heaviest first in the order tests/conftest.py sorts them, which
# --no-loadscope-reorder keeps).
# The 30 slowest tests are listed at the end, so every CI log shows where the time goes.
# The browser tests of animation.html (tests/test_viewer.py) run Debian's Chromium; on a Debian
# machine without it, `make test` installs it (apt-get install chromium: about 25 s), as root or
# through sudo without a password. Where it cannot, those tests skip and say why.
APT := $(shell [ "$$(id -u)" = 0 ] && echo apt-get || echo sudo -n apt-get)
browser:
	@command -v chromium >/dev/null 2>&1 || { command -v apt-get >/dev/null 2>&1 && \
	  { $(APT) install -y -q chromium >/dev/null || { $(APT) update -q >/dev/null && \
	    $(APT) install -y -q chromium >/dev/null; }; }; } || \
	  echo "make: no Chromium (Debian: apt-get install chromium); the browser tests will skip" >&2

test: $(STAMP) browser
	$(PY) -m pytest -n auto --dist loadgroup --no-loadscope-reorder --durations=30; status=$$?; \
	if [ $$status -eq 5 ]; then echo "make test: pytest collected no tests" >&2; fi; exit $$status

# The fast subset for iteration: everything but the slow reproductions.
test-fast: $(STAMP) browser
	$(PY) -m pytest -n auto --dist loadgroup --no-loadscope-reorder -m "not slow"

bench: $(STAMP)
	$(PY) benchmarks/bridge.py
	$(PY) benchmarks/ocp.py
	$(PY) benchmarks/nlp_build.py
	$(PY) benchmarks/closed_loop.py
	$(PY) benchmarks/nmpc.py
	$(PY) benchmarks/zoo.py
	$(PY) benchmarks/obstacles.py
	$(PY) benchmarks/brakes.py
	$(PY) benchmarks/seed001.py
	$(PY) benchmarks/flexible.py
	$(PY) benchmarks/viewer.py
	$(PY) benchmarks/sweep.py

lint: $(STAMP)
	$(VENV)/bin/ruff check planner tests benchmarks
	$(VENV)/bin/ruff format --check planner tests benchmarks

format: $(STAMP)
	$(VENV)/bin/ruff format planner tests benchmarks
	$(VENV)/bin/ruff check --fix planner tests benchmarks

clean:
	rm -rf build $(VENV)
