# LineGear: setup, main job, tests.  All targets run tools/setup.sh first (idempotent).
PY := /usr/bin/python3
DESIGN ?= examples/table1_no2.toml
OUT ?= build/demo

.PHONY: setup demo test test-core test-gui bench
setup:
	bash tools/setup.sh

# The main job on the built-in default design (Table 1 pair No. 2).
demo: setup
	mkdir -p $(OUT)
	linegear check $(DESIGN)
	linegear sliding $(DESIGN) --csv $(OUT)/sliding.csv --png $(OUT)/sliding.png

# The whole test suite (what .ci/run runs).
test: setup
	$(PY) -m pytest -q -p no:cacheprovider tests

bench: setup
	for b in benchmarks/*.py; do $(PY) $$b || exit 1; done
