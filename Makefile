# coop: every target sets up what is missing first (scripts/setup.sh is
# idempotent: pinned packages are installed once, the workspace rebuilt).
SHELL := /bin/bash
.DEFAULT_GOAL := help
SCENARIO ?=
SIM ?=
STUDY ?= demo_goal_region
CRITERION ?=

.PHONY: help setup test demo bench soak up study clean

help:
	@echo "make demo   set up, then plan -> dynamics -> recording on the default scenario"
	@echo "make test   set up, then run every test (colcon test + tests/)"
	@echo "make up     set up, then run the nodes until Ctrl-C (on ROS_DOMAIN_ID; SIM=1: with the MuJoCo arms)"
	@echo "make bench  set up, then run the benchmarks (tables + bench/results/*.json)"
	@echo "make soak   set up, then 1000 sequential plans through the nodes (bench/results/soak.json)"
	@echo "make study  set up, then run a study and draw its map (STUDY=demo_goal_region: config/studies/<name>.yaml)"
	@echo "make setup  only set up (.venv with pinned packages, build ros2_ws)"
	@echo "make clean  remove the build and the venv"

setup:
	@scripts/setup.sh

test: setup
	@scripts/run_tests.sh

demo: setup
	@scripts/demo.sh $(SCENARIO) $(CRITERION)

up: setup
	@scripts/up.sh $(if $(filter 1 true,$(SIM)),--sim,)

bench: setup
	@scripts/bench.sh

soak: setup
	@source env.sh && export ROS_DOMAIN_ID=$${ROS_DOMAIN_ID:-$$(( (RANDOM % 100) + 1 ))} && python bench/soak.py

study: setup
	@source env.sh && python -m coop_study run config/studies/$(STUDY).yaml --out runs/studies/$(STUDY) \
	  && python -m coop_study plot runs/studies/$(STUDY)

clean:
	rm -rf .venv ros2_ws/build ros2_ws/install ros2_ws/log ros2_ws/build.log
