# merging: `make demo` runs the main job, `make test` runs every test and lint. Both set up first.
SHELL := /bin/bash
.DEFAULT_GOAL := demo

VENV_STAMP := .venv/.installed
BUILD_STAMP := install/.built
PACKAGES := tf2_msgs merging_interfaces merging_core merging_ros merging_planner_node merging_axis_driver merging_sim merging_bringup merging_panel merging_metrology
PACKAGE_FILES := $(shell find $(PACKAGES) -type f -not -path '*/__pycache__/*' -not -path '*/.pytest_cache/*' -not -name '*.egg-info' 2>/dev/null)
ENV := source ./env.sh &&
ARGS ?=

.PHONY: setup build lint format test demo bench clean

setup: $(BUILD_STAMP)

$(VENV_STAMP): requirements.lock scripts/setup_venv.sh scripts/system_packages.sh
	./scripts/system_packages.sh
	./scripts/setup_venv.sh
	touch $@

$(BUILD_STAMP): $(VENV_STAMP) $(PACKAGE_FILES) scripts/build_workspace.sh
	./scripts/build_workspace.sh
	touch $@

build: $(BUILD_STAMP)

lint: setup
	$(ENV) ruff check . && ruff format --check .

format: setup
	$(ENV) ruff format . && ruff check --fix .

test: setup lint
	$(ENV) python -m pytest

demo: setup
	$(ENV) merging-demo $(ARGS)

bench: setup
	$(ENV) python tests/benchmarks/bench_planner.py
	$(ENV) python tests/benchmarks/bench_system.py
	$(ENV) python tests/benchmarks/bench_replay.py

clean:
	rm -rf build install log .venv
