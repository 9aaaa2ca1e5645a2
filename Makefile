# railtune: two entry points on a fresh machine.
#   make reproduce   — create .venv from requirements.lock (if missing), run both papers' studies into results/
#   make test        — same environment, the whole test suite (ruff + pytest)
PYTHON ?= python3
# BLAS threads only slow down the many small matrices of the hot path (measured 2x under load)
export OMP_NUM_THREADS = 1
export OPENBLAS_NUM_THREADS = 1
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: reproduce test lint bench clean tools report-shots bytecode

$(STAMP): requirements.lock pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip==26.3
	$(BIN)/python -m pip install --quiet -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

# railtune's own bytecode, as a regular (non-editable) install has it: Python then compiles none of its ~200
# modules at each start (0.1 s of every command, and of every test worker and subprocess, where
# PYTHONDONTWRITEBYTECODE is set as on the project machine); a stale .pyc is recompiled in memory, never used
bytecode: $(STAMP)
	$(BIN)/python -m compileall -q railtune

reproduce: $(STAMP) bytecode
	$(BIN)/railtune reproduce all --out results

# the tests compile the exported C controllers (issue 17): a C99 compiler from Debian when there is none;
# they drive the explorer in a real headless browser (issue 18): Debian's chromium and its driver when missing
tools:
	@command -v cc >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq gcc libc6-dev; }
	@{ command -v chromium && command -v chromedriver; } >/dev/null 2>&1 || { apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null; }

test: $(STAMP) tools bytecode
	$(BIN)/ruff check .
	MPLBACKEND=Agg $(BIN)/python -m pytest

# screenshots of both papers' reports and one user-study report at 1400 and 400 px (issue 20)
report-shots: $(STAMP) tools
	test -f results/tilt-pid-2017/report.html -a -f results/fo-skyhook-2018/report.html || \
		$(BIN)/railtune reproduce all --out results
	$(BIN)/railtune run examples/studies/skyhook-robust-front.toml --out results/studies
	$(BIN)/python tools/report_shots.py results/tilt-pid-2017/report.html results/fo-skyhook-2018/report.html \
		results/studies/skyhook-robust-front/report.html --out results/report-shots

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_quarter_car.py

clean:
	rm -rf $(VENV) results .pytest_cache .ruff_cache .hypothesis
	find railtune -name __pycache__ -type d -prune -exec rm -rf {} +
