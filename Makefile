# Thin wrapper over CMake: `make`, `make test`, `make run`, `make bench`, `make verify-ci`, `make verify-seeds`,
# `make test-sanitize`, `make fuzz`, `make test-mpi`, `make paper-mpi`.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
RUN_DIR ?= runs/cornell
SCENE ?= scenes/cornell_paper.scene

SANITIZE_DIR ?= build-sanitize
FUZZ_DIR ?= build-fuzz
FUZZ_SECONDS ?= 60
MPI_DIR ?= build-mpi

.PHONY: all configure test test-sanitize mpi-build test-mpi paper-mpi fuzz run pipeline bench verify-ci verify-seeds clean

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

# The build with Open MPI (apt-get install -y libopenmpi-dev openmpi-bin) and its tests, mpirun -n 2 and 3 on
# this machine among them.
mpi-build:
	@test -f $(MPI_DIR)/CMakeCache.txt || cmake -S . -B $(MPI_DIR) -DCMAKE_BUILD_TYPE=Release -DBDPM_MPI=ON
	cmake --build $(MPI_DIR) -j $(JOBS) --target bdpm bdpm_tests

test-mpi: mpi-build
	cd $(MPI_DIR) && ./bdpm_tests "[mpi]"

# The paper's experiment over RANKS MPI processes of THREADS threads each, at both radii: the coefficient
# estimates (PAPER_ITERATIONS = 10^4 iterations of N_C = 25 at 256x256, N_L = 10^4), checkpointed every 100
# iterations, so that after a fault it resumes; the time sums measured on every rank's machine (runs of N_L = 10^4
# and 50 camera rays per pixel on average), of which rank 0's choose the rays, as those of a machine like the ones
# that render (paper_notes.md section 7, "Many machines"); the optimal rays; and the render with them
# (PAPER_RENDER_ITERATIONS), split over the same ranks. On a cluster: make paper-mpi MPIRUN="mpirun --hostfile
# hosts --map-by node" RANKS=16 THREADS=0 (one rank per machine, all its cores).
MPIRUN ?= mpirun
RANKS ?= 2
THREADS ?= 1
PAPER_ESTIMATES ?= runs/paper-mpi
PAPER_ITERATIONS ?= 10000
PAPER_TIMING_ITERATIONS ?= 4
PAPER_RENDER_ITERATIONS ?= 1024
paper-mpi: mpi-build
	for radius in 0.0083 0.0015; do \
	  out=$(PAPER_ESTIMATES); common="--radius $$radius --direct shadow --threads $(THREADS)"; \
	  $(MPIRUN) -n $(RANKS) $(MPI_DIR)/bdpm estimate scenes/cornell_paper.scene --out $$out/estimate_R$$radius \
	    --iterations $(PAPER_ITERATIONS) --camera-paths 25 --light-paths 10000 $$common \
	    --checkpoint-every 100 --resume || exit $$?; \
	  $(MPIRUN) -n $(RANKS) $(MPI_DIR)/bdpm timing scenes/cornell_paper.scene --coeffs $$out/estimate_R$$radius/coeffs.exr \
	    --out $$out/timing_R$$radius --iterations $(PAPER_TIMING_ITERATIONS) --light-paths 10000 --mean-rays 50 \
	    --seed 2 $$common || exit $$?; \
	  $(MPI_DIR)/bdpm optimize --coeffs $$out/estimate_R$$radius/coeffs.exr --timing $$out/timing_R$$radius/rank0/timing.json \
	    --eps 0.1 --nc-min 5 --nc-max 50 --out $$out/optimal_R$$radius || exit $$?; \
	  light_paths=$$($(MPI_DIR)/bdpm query $$out/optimal_R$$radius/optimal.json light_paths) || exit $$?; \
	  $(MPIRUN) -n $(RANKS) $(MPI_DIR)/bdpm render scenes/cornell_paper.scene --out $$out/render_R$$radius \
	    --camera-map $$out/optimal_R$$radius/optimal.exr --light-paths $$light_paths \
	    --iterations $(PAPER_RENDER_ITERATIONS) --seed 3 $$common || exit $$?; \
	done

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
	rm -rf $(BUILD_DIR) $(SANITIZE_DIR) $(FUZZ_DIR) $(MPI_DIR)
