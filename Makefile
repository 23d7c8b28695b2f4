# Two commands do all the set-up: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test test-fast lint typecheck pytest docs cli-reference models bench bench-quick soak fuzz evaluate clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/wigwag demo --out out/demo

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests benchmarks docs/hooks

typecheck: $(STAMP)
	$(VENV)/bin/mypy

# Two workers (pytest-xdist); the DDS, signal and deadline tests share one (tests/conftest.py).
# A short temporary folder: the CLI wraps messages at 80 columns, and the tests look for
# the whole file names in them.
pytest: $(STAMP)
	$(VENV)/bin/pytest -q -n 2 --dist loadgroup --basetemp="$$(mktemp -d /tmp/ww.XXXXXX)"

# The documentation site, into site/; any warning (a broken link, a page missing from the nav,
# a docstring griffe cannot read) fails the build. Material's end-of-life banner is silenced.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --quiet

# docs/cli.md's command reference, written anew from the program's --help (committed, so it
# reads on GitHub; the tests and `make docs` fail when it no longer matches the program).
cli-reference: $(STAMP)
	$(PY) docs/hooks/cli_reference.py

test: lint typecheck pytest docs bench-quick

# The fast tier, pytest only (no lint, types, docs or benchmarks): every test but those marked
# realdata, slow, jit, dds or subprocess (pyproject.toml says what each means), with the
# compiled kernels off (WIGWAG_NO_JIT=1: their numpy references run, so nothing compiles even
# on a fresh clone; `make test` runs the compiled ones). 2,298 tests in
# 52 to 76 s, median 57 s of three runs, on this project's 2-core machine on 2026-12-25 at a
# load average of 1.4 to 2.2 (the full pytest run: 3,014 tests, 9 min 49 s on a fresh clone).
# `make test` stays the whole gate and runs every test.
test-fast: $(STAMP)
	WIGWAG_NO_JIT=1 $(VENV)/bin/pytest -q -n 2 --dist loadgroup -p no:cacheprovider \
		-m "not (realdata or slow or jit or dds or subprocess)" --basetemp="$$(mktemp -d /tmp/ww.XXXXXX)"

# Every shipped model (src/wigwag/models: the hand models, the spotter, the arm classifier, the
# negatives library) rebuilt from ../shared/data, each with its card, and docs/models.md from
# the cards. Seeded: the rebuilt files answer as the committed ones (tests/learn/test_shipped_models.py).
models: $(STAMP)
	$(PY) -m wigwag.learn.shipped --docs docs/models.md

# Every benchmark, one after the other, then issue 15's table of goals into the README and
# docs/performance.md (between their bench-table markers) and out/bench/table.md.
# About 10 minutes on 2 cores.
bench: $(STAMP)
	$(PY) benchmarks/run_all.py --readme README.md docs/performance.md

# Each benchmark in its quick mode (no goal checked): a broken one fails CI. 120 s in all, 1.6
# to 26 s each, measured in a fresh clone's .ci/run on the otherwise idle 2-core machine on
# 2026-12-25 (the kernels compiled); a busier machine takes longer.
bench-quick: $(STAMP)
	$(PY) benchmarks/run_all.py --quick --out out/bench-quick

# Memory over an hour of input (the README's soak figure and docs/soak.png).
soak: $(STAMP)
	$(PY) benchmarks/soak.py --minutes 60 --plot docs/soak.png --compare docs/soak_before.json

# The suite's fuzz tests with thousands of malformed inputs per kind (CI runs 200).
fuzz: $(STAMP)
	$(PY) benchmarks/fuzz_inputs.py --cases 2000

# Accuracy on the real datasets in ../shared/data (the README's tables).
evaluate: $(STAMP)
	$(PY) benchmarks/eval_body_poses.py
	$(PY) benchmarks/eval_hands.py
	$(PY) benchmarks/eval_finger_codes.py
	$(PY) benchmarks/eval_open_set.py
	$(PY) benchmarks/eval_sequences.py
	$(PY) benchmarks/eval_shipped_models.py

clean:
	rm -rf $(VENV) out build site src/*.egg-info .pytest_cache .mypy_cache .ruff_cache
