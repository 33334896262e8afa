# Thin wrapper over CMake: `make`, `make test`, `make run`, `make bench`, `make verify-ci`, `make verify-seeds`.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
RUN_DIR ?= runs/cornell
SCENE ?= scenes/cornell_paper.scene

.PHONY: all configure test run pipeline bench verify-ci verify-seeds clean

all: configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

configure:
	@test -f $(BUILD_DIR)/CMakeCache.txt || cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release

test: all
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

# The paper's experiment on its Cornell box (verifier profile `default`): runs, report, verdicts.
run: all
	scripts/run_experiment.sh $(BUILD_DIR) $(SCENE) $(RUN_DIR) default

# Only the paper's pipeline: estimate -> timing -> optimize -> render with the optimal rays.
pipeline: all
	scripts/paper_pipeline.sh $(BUILD_DIR)/bdpm $(SCENE) runs/pipeline

bench: all
	$(BUILD_DIR)/bdpm_bench $(CURDIR)

# The verifier's ci profile (about a minute), and the same with five seeds.
verify-ci: all
	scripts/run_experiment.sh $(BUILD_DIR) $(SCENE) runs/verify-ci ci

verify-seeds: all
	for seed in 1 2 3 4 5; do scripts/run_experiment.sh $(BUILD_DIR) $(SCENE) runs/verify-seed$$seed ci $$seed; done

clean:
	rm -rf $(BUILD_DIR)
