# SWIFT health monitor: set-up, tests, demo. Every target creates .venv/ when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
PACKAGES := swift_msgs_py swift_sim swift_control swift_fdi
SETUP_FILES := $(foreach p,$(PACKAGES),$(p)/setup.py $(p)/package.xml)

# Keep DDS discovery on this machine unless the user says otherwise (docs/design.md).
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export MPLBACKEND ?= Agg
# The real ALFA flights (the development copy beside the repository; ALFA=... elsewhere).
ALFA ?= ../shared/data/alfa

.PHONY: setup test test-fast demo figures launch reproduce scorecard models bags lint format bench colcon clean

setup: $(STAMP)

$(STAMP): requirements.txt $(SETUP_FILES)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.txt
	$(BIN)/python -m pip install --quiet --no-deps $(foreach p,$(PACKAGES),-e ./$(p))
	touch $(STAMP)

# The tests without ROS 2 on both cores (a file per worker at a time, so its module fixtures
# run once), then those that bring up nodes over DDS alone, in order (tests/conftest.py).
PYTEST_WORKERS ?= 2
test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest -q -m "not ros" -n $(PYTEST_WORKERS) --dist loadfile
	$(BIN)/python -m pytest -q -m ros

test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

# The main job: the SIL graph over DDS, a 50% elevator LOE injected through the service at
# 120 s sim time, a bag recorded under bags/, a summary and a plot in demo_out/.
demo: $(STAMP)
	$(BIN)/swift-fdi demo --out demo_out

# The paper's flights and figures (open and closed loop), no ROS.
figures: $(STAMP)
	$(BIN)/swift-fdi figures --out figures_out

# The SIL graph in real time until Ctrl-C (ARGS="real_time_factor:=5 turbulence:=light").
launch: $(STAMP)
	$(BIN)/swift-launch swift_sim sil.launch.xml $(ARGS)

# The paper's five tests side by side with its tables, plus the flight-level evaluation.
reproduce: $(STAMP)
	$(BIN)/swift-fdi reproduce --out reproduce_out

# Every monitor against the detection limit on a Monte Carlo campaign (docs/scorecard.md).
scorecard: $(STAMP)
	$(BIN)/swift-fdi scorecard --out scorecard_out

# The three models the monitor nodes load, shipped in swift_fdi/swift_fdi/models (joblib files
# + manifest.json with their sha256), and the residual models (features:=innovation) in
# swift_fdi/swift_fdi/residual_models; each detector with its alarm rule per turbulence level
# from the false-alarm budget (108 calibration flight-hours per feature set; about 25 min on 2
# cores, and 15 for the paper's models' rule, 2026-12-22); the same command writes the same
# model files.
models: $(STAMP)
	$(BIN)/swift-fdi train --out swift_fdi/swift_fdi/models
	$(BIN)/swift-fdi calibrate-alarm --model-dir swift_fdi/swift_fdi/models
	$(BIN)/swift-fdi calibrate-response --out swift_fdi/swift_fdi/models/control_response.json
	$(BIN)/swift-fdi train --features innovation --out swift_fdi/swift_fdi/residual_models

# The sample bags under bags/: four SIL flights recorded from the graph, and three real ALFA
# flights converted (ALFA=path/to/alfa; the default is the development copy beside the repo).
# Existing bags are kept: remove one to record it again.
bags: $(STAMP)
	$(BIN)/swift-fdi sample-bags --out bags $(if $(wildcard $(ALFA)),--alfa $(ALFA))

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/python bench/sim_speed.py
	$(BIN)/python bench/fdi_speed.py
	$(BIN)/python bench/graph_latency.py --repeats 3
	$(BIN)/python bench/monitor_memory.py
	$(BIN)/python bench/replay_speed.py
	$(BIN)/python bench/log_throttle.py
	$(BIN)/python bench/scorecard_speed.py
	$(if $(wildcard $(ALFA)),$(BIN)/python bench/alfa_eval.py --path $(ALFA))

# The ROS 2 way: build the four packages with colcon into build/ and install/.
colcon: $(STAMP)
	. $(BIN)/activate && colcon build --base-paths $(PACKAGES)

clean:
	rm -rf build install log demo_out figures_out reproduce_out .pytest_cache
	find . -name '*.nbi' -o -name '*.nbc' | xargs rm -f  # numba caches
