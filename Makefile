# Thin wrapper over CMake: `make`, `make test`, `make run`, `make bench`, `make verify-ci`, `make verify-seeds`,
# `make test-sanitize`, `make fuzz`.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
RUN_DIR ?= runs/cornell
SCENE ?= scenes/cornell_paper.scene

SANITIZE_DIR ?= build-sanitize
FUZZ_DIR ?= build-fuzz
FUZZ_SECONDS ?= 60

.PHONY: all configure test test-sanitize fuzz run pipeline bench verify-ci verify-seeds clean

all: configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

configure:
	@test -f $(BUILD_DIR)/CMakeCache.txt || cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release

test: all
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

# The unit tests built with AddressSanitizer and UndefinedBehaviorSanitizer (.ci/run runs it after make test).
test-sanitize:
	@test -f $(SANITIZE_DIR)/CMakeCache.txt || cmake -S . -B $(SANITIZE_DIR) -DCMAKE_BUILD_TYPE=Release -DBDPM_SANITIZE=ON
	cmake --build $(SANITIZE_DIR) -j $(JOBS) --target bdpm_tests
	cd $(SANITIZE_DIR) && ctest --output-on-failure -j $(JOBS)

# libFuzzer on every reader of outside input for FUZZ_SECONDS each (needs clang: apt-get install -y clang).
fuzz:
	@command -v clang++ > /dev/null || { echo "make fuzz needs clang++ (apt-get install -y clang)"; exit 2; }
	@test -f $(FUZZ_DIR)/CMakeCache.txt || cmake -S . -B $(FUZZ_DIR) -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++ -DBDPM_FUZZ=ON
	cmake --build $(FUZZ_DIR) -j $(JOBS) --target bdpm_fuzz bdpm_fuzz_seeds
	fuzz/run_fuzzers.sh $(FUZZ_DIR) $(CURDIR) $(FUZZ_SECONDS)

# The paper's experiment on its Cornell box (verifier profile `default`): runs, report, verdicts.
run: all
	scripts/run_experiment.sh $(BUILD_DIR) $(SCENE) $(RUN_DIR) default

# Only the paper's pipeline: estimate -> timing -> optimize -> render with the optimal rays.
pipeline: all
	scripts/paper_pipeline.sh $(BUILD_DIR)/bdpm $(SCENE) runs/pipeline

bench: all
	$(BUILD_DIR)/bdpm_bench $(CURDIR)

# The verifier's ci profile (about 4 minutes), and the same on SEED_COUNT seeds from FIRST_SEED (LOADED=1:
# beside a busy neighbour), tallied in runs/verify-seeds/summary.tsv.
FIRST_SEED ?= 3001
SEED_COUNT ?= 20
verify-ci: all
	scripts/run_experiment.sh $(BUILD_DIR) $(SCENE) runs/verify-ci ci

verify-seeds: all
	scripts/verify_seeds.sh $(BUILD_DIR) $(SCENE) runs/verify-seeds $(FIRST_SEED) $(SEED_COUNT) $(if $(LOADED),loaded,)

clean:
	rm -rf $(BUILD_DIR) $(SANITIZE_DIR) $(FUZZ_DIR)
