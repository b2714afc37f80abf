# LineGear: setup, main job, tests.  All targets run tools/setup.sh first (idempotent).
PY := /usr/bin/python3
DESIGN ?= examples/table1_no2.toml
OUT ?= build/demo

.PHONY: setup demo test test-core test-gui screenshots bench
setup:
	bash tools/setup.sh

# The main job on the built-in default design (Table 1 pair No. 2).
demo: setup
	mkdir -p $(OUT)
	linegear check $(DESIGN)
	linegear mesh-check $(DESIGN) --steps 12 --json $(OUT)/meshcheck.json --png $(OUT)/meshcheck.png
	linegear export $(DESIGN) --out $(OUT)

# The whole test suite (what .ci/run runs).
test: setup
	$(PY) -m pytest -q -p no:cacheprovider tests

# The GUI tests alone (the real FreeCAD under xvfb-run); screenshots in build/screenshots/.
test-gui: setup
	$(PY) -m pytest -q -p no:cacheprovider tests/test_guiharness.py tests/test_gui_workbench.py \
		tests/test_gui_nodeps.py

# Refresh the README's workbench screenshots from the GUI test's output.
screenshots: test-gui
	mkdir -p docs/screenshots
	cp build/screenshots/pair_editor.png build/screenshots/sliding_plot.png docs/screenshots/

bench: setup
	for b in benchmarks/*.py; do $(PY) $$b || exit 1; done
