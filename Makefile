# Thin wrapper over CMake: `make`, `make test`, `make run`, `make bench`.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
RUN_DIR ?= runs/cornell

.PHONY: all configure test run bench clean

all: configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

configure:
	@test -f $(BUILD_DIR)/CMakeCache.txt || cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release

test: all
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

run: all
	scripts/paper_pipeline.sh $(BUILD_DIR)/bdpm scenes/cornell_paper.scene $(RUN_DIR)

bench: all
	$(BUILD_DIR)/bdpm_bench $(CURDIR)

clean:
	rm -rf $(BUILD_DIR)
