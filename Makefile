# The two commands of the README: `make demo` and `make test`. Everything sets itself up.
SHELL := /bin/bash
.SHELLFLAGS := -e -o pipefail -c
ENV := source ./env.sh

.PHONY: setup up demo test test-fast lint bench lt-train lt-eval lt-seeds maps clean

setup:  ## venv with pinned deps, ROS wheel path fix, colcon build (fast when nothing changed)
	bash tools/setup.sh

up: setup  ## start the whole node graph in the foreground; prints READY; Ctrl-C stops it
	$(ENV) && python tools/launch_graph.py $(if $(MAP),--map $(MAP)) \
	  $(if $(NAMESPACE),--namespace $(NAMESPACE)) $(foreach p,$(PARAMS),--param $(p)) \
	  $(if $(ZENOH_LISTEN),--zenoh-listen $(ZENOH_LISTEN)) \
	  $(if $(ZENOH_CONNECT),--zenoh-connect $(ZENOH_CONNECT))

demo: setup  ## start the graph, ground and execute one real command, print it all, shut down
	$(ENV) && python tools/demo.py

test: setup  ## every test: core, node and integration tiers
	$(ENV) && python -m pytest

test-fast: setup  ## core and node tiers only (no whole-graph integration tests)
	$(ENV) && python -m pytest -m "not integration"

lint: setup  ## ruff on everything, mypy on the ROS-free cores and the evaluation package
	$(ENV) && ruff check . && mypy --ignore-missing-imports --follow-imports=silent \
	  ros2_ws/src/lang2ltl2_ltl/lang2ltl2_ltl \
	  ros2_ws/src/semantic_map/semantic_map/core ros2_ws/src/apmdp_planner/apmdp_planner/core \
	  ros2_ws/src/lang2ltl2_grounding/lang2ltl2_grounding/core \
	  ros2_ws/src/lang2ltl2_zenoh/lang2ltl2_zenoh/core \
	  ros2_ws/src/lang2ltl2_eval/lang2ltl2_eval

bench: setup  ## benchmarks (not tests): planner timing table, lifted-translation latency
	$(ENV) && python bench/bench_planner.py && python bench/bench_lt.py

lt-train: setup  ## retrain the lifted-translation model (writes the shipped weights)
	$(ENV) && lang2ltl2 lt train

lt-eval: setup  ## accuracy table of the lifted-translation model per split and pattern
	$(ENV) && lang2ltl2 lt eval --split all

LT_SEEDS_DIR ?= /tmp/lang2ltl2-lt-seeds
LT_TRAIN_FLAGS ?=
lt-seeds: setup  ## the training recipe on utterance splits 1-4 (one ensemble each, ~28 min apiece)
	$(ENV) && for seed in 1 2 3 4; do \
	  lang2ltl2 lt train --split-seed $$seed --out $(LT_SEEDS_DIR)/seed$$seed --no-progress \
	    $(LT_TRAIN_FLAGS) && \
	  lang2ltl2 lt eval --split utterance --seed $$seed --model-dir $(LT_SEEDS_DIR)/seed$$seed \
	    --no-retrieval | sed -n 3p; done

clean:
	rm -rf ros2_ws/build ros2_ws/install ros2_ws/log
