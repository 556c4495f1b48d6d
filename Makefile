# ftceval: every target works from a fresh clone where only python3 exists.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install test lint demo bench clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,dask]'  # dask: the cluster tests and bench
	touch $(STAMP)

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy src

test: lint
	$(BIN)/pytest -n 2 --durations=12

demo: $(STAMP)
	$(BIN)/ftceval assess scenarios/

bench: $(STAMP)
	mkdir -p build
	$(BIN)/python benchmarks/run.py --output build/bench.json

clean:
	rm -rf $(VENV) build dist src/*.egg-info .pytest_cache .mypy_cache .ruff_cache .hypothesis
	find . -name __pycache__ -type d -prune -exec rm -rf {} +

REPRO := build/reproduction
PAPER := scenarios/pasteurization/heater-10steps.yaml scenarios/pasteurization/heater-5steps.yaml scenarios/robot/omega-faults.yaml

.PHONY: reproduce schema
reproduce: $(STAMP)
	mkdir -p $(REPRO)
	$(BIN)/ftceval assess $(PAPER) --format markdown --output $(REPRO)/results.md
	$(BIN)/ftceval assess $(PAPER) --format json --output $(REPRO)/results.json
	$(BIN)/ftceval plot scenarios/pasteurization/heater-10steps.yaml --kind all --out $(REPRO)/pasteurization.png
	$(BIN)/ftceval plot scenarios/pasteurization/heater-10steps-frozen.yaml --kind sets --out $(REPRO)/pasteurization-frozen.png
	$(BIN)/ftceval plot scenarios/robot/omega-faults.yaml --kind all --dims 0,1 --out $(REPRO)/robot.png
	$(BIN)/ftceval plot scenarios/robot/omega-faults.yaml --kind sets --dims 0,2 --out $(REPRO)/robot-ex-eth.png
	@echo "written to $(REPRO)/"

schema: $(STAMP)  # the package data, and the copy editors point at
	$(BIN)/python -c 'import ftceval.scenario.schema as s; print(s.schema_text(), end="")' \
		> src/ftceval/scenario/ftceval.schema.json
	cp src/ftceval/scenario/ftceval.schema.json scenarios/ftceval.schema.json

# Mutation testing of the enclosure and certificate code (design §3; not part of make test).
# Configured in pyproject.toml [tool.mutmut] (modules to mutate, tests to run) and
# benchmarks/mutation_scope.toml (functions kept out: messages, formatting, witness search).
# MUTANTS narrows it, e.g. make mutate MUTANTS='ftceval.sets.containment*' (a named mutant is
# rerun even when mutants/ holds its result); MUTATE_JOBS workers (default 1: the machine is
# shared), at nice 19. Results and wall-clock time: build/mutation.md. mutmut caches mutants
# and results in mutants/; remove it after a run interrupted while generating mutants, or
# after a change of benchmarks/mutation_scope.toml (mutants are regenerated only for changed
# sources). Every run first runs the selected tests once under coverage, then once more
# clean (from a fresh clone, idle machine: venv 50 s, mutant generation with the coverage run
# 57 s, test mapping 35 s), then the mutants, cheapest first; a killed mutant stops at its
# first failing test, but the forkserver does not order a mutant's tests fastest first.
# Counts and runtimes of the last run: benchmarks/mutation_results.md. The tests run under
# the hypothesis profile "mutation" (tests/conftest.py: 4 examples, no shrinking,
# derandomized);
# benchmarks/mutation_recheck.py reruns the survivors under "ci" (what the cheap profile
# lets through); with --only NAME... --also TEST... it checks that a new test kills them.
MUTANTS ?=
MUTATE_JOBS ?= 1
.PHONY: mutate
mutate: $(STAMP)
	mkdir -p build
	start=$$(date +%s) && \
	env -u PYTHONPATH FTCEVAL_HYPOTHESIS_PROFILE=mutation OPENBLAS_NUM_THREADS=1 \
		COVERAGE_RCFILE=$(CURDIR)/benchmarks/mutation_scope.toml \
		nice -n 19 $(BIN)/mutmut run --max-children $(MUTATE_JOBS) $(MUTANTS) && \
	$(BIN)/python benchmarks/mutation_report.py --output build/mutation.md \
		--runtime $$(( $$(date +%s) - start ))
