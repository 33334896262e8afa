cmake_minimum_required(VERSION 3.16)
project(bdpm_ref LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow)
# No FMA contraction anywhere: the watertight triangle test needs a * b - c * d rounded as written, and the
# images stay the same bits whatever -march allows.
add_compile_options(-ffp-contract=off)
# sqrt without errno (nothing reads it after a math call): a loop over a wavefront's paths can then vectorise
# its square roots; the results are the same IEEE square roots.
add_compile_options(-fno-math-errno)
# Every function starts on a cache line, so that an edit in one function does not move the code of the next
# ones against the lines and the branch predictor's tables: with 16-byte starts, a change in the camera part
# of the camera-and-merge job read merge CPU 0.976 in scripts/ab_render.sh, and 1.000 with this (paper_notes.md
# section 8, stop 29).
add_compile_options(-falign-functions=64)
# The SIMD ray casters are plain loops over fixed-width arrays; -march=native lets the compiler use the
# machine's full vector width (AVX-512 here). OFF gives a portable x86-64 build with the same results.
option(BDPM_NATIVE "Compile for the building machine's instruction set (-march=native)" ON)
if(BDPM_NATIVE)
  add_compile_options(-march=native)
endif()

# AddressSanitizer + UndefinedBehaviorSanitizer for CI (build folder build-sanitize, `make test-sanitize`):
# -O1 with line tables (-g1: the reports keep file and line, and the build takes far less than with full
# debug information), assertions on, and the first error aborts the test (no recovery).
# GCC's "undefined" leaves out float-cast-overflow (a NaN or huge float converted to an integer): named here.
option(BDPM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# libFuzzer (clang only): `make fuzz` configures build-fuzz with clang++ and BDPM_FUZZ=ON, builds bdpm_fuzz and
# bdpm_fuzz_seeds, and runs every fuzz target for a fixed time (fuzz/run_fuzzers.sh).
option(BDPM_FUZZ "Build the libFuzzer program bdpm_fuzz with ASan and UBSan (clang only)" OFF)
set(BDPM_SANITIZERS address,undefined,float-cast-overflow)
if(BDPM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "BDPM_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(CMAKE_CXX_FLAGS_RELEASE "-O1 -g")
  add_compile_options(-fsanitize=fuzzer-no-link,${BDPM_SANITIZERS} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${BDPM_SANITIZERS})
elseif(BDPM_SANITIZE)
  set(CMAKE_CXX_FLAGS_RELEASE "-O1 -g1")
  add_compile_options(-fsanitize=${BDPM_SANITIZERS} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${BDPM_SANITIZERS})
endif()

find_package(Threads REQUIRED)
find_package(OpenEXR CONFIG QUIET)
if(NOT OpenEXR_FOUND)
  message(FATAL_ERROR "OpenEXR not found: install Debian's package libopenexr-dev (apt-get install -y libopenexr-dev)")
endif()
find_package(Catch2 QUIET)
if(NOT Catch2_FOUND)
  message(FATAL_ERROR "Catch2 v2 not found: install Debian's package catch2 (apt-get install -y catch2)")
endif()

# The paper's formulas and the readers and writers of files alone: what the verifier may link.
file(GLOB BDPM_FORMULA_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_SOURCE_DIR}/ref/optimiser/*.cpp ${CMAKE_SOURCE_DIR}/ref/io/*.cpp)
add_library(bdpm_formulas STATIC ${BDPM_FORMULA_SOURCES})
target_include_directories(bdpm_formulas PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(bdpm_formulas PUBLIC OpenEXR::OpenEXR OpenEXR::OpenEXRCore)

# The renderer, on top of the formulas (compiled once, for both); ref/ never includes verify/.
file(GLOB BDPM_REF_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/ref/*/*.cpp)
list(FILTER BDPM_REF_SOURCES EXCLUDE REGEX "/ref/(cli|optimiser|io)/")
add_library(bdpm_ref STATIC ${BDPM_REF_SOURCES})
target_include_directories(bdpm_ref PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(bdpm_ref PUBLIC bdpm_formulas Threads::Threads)
# Optional: bdpm estimate's iterations split over MPI ranks (Debian's libopenmpi-dev and openmpi-bin); off by
# default, so that the plain build needs nothing more. Without it ref/distributed has one rank.
option(BDPM_MPI "build bdpm with Open MPI (mpirun -n K bdpm estimate ...)" OFF)
if(BDPM_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_link_libraries(bdpm_ref PUBLIC MPI::MPI_CXX)
  target_compile_definitions(bdpm_ref PUBLIC BDPM_MPI=1)
  find_program(BDPM_MPIEXEC NAMES mpirun mpiexec REQUIRED)
endif()

file(GLOB BDPM_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/ref/cli/*.cpp)
add_executable(bdpm ${BDPM_CLI_SOURCES})
target_link_libraries(bdpm PRIVATE bdpm_ref)

# The verifier: a library (what the tests link) and the program; it links only the formulas and readers.
file(GLOB BDPM_VERIFY_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/verify/*.cpp)
list(FILTER BDPM_VERIFY_SOURCES EXCLUDE REGEX "/verify/main.cpp$")
add_library(bdpm_verify STATIC ${BDPM_VERIFY_SOURCES})
target_link_libraries(bdpm_verify PUBLIC bdpm_formulas)
add_executable(bdpm-verify ${CMAKE_SOURCE_DIR}/verify/main.cpp)
target_link_libraries(bdpm-verify PRIVATE bdpm_verify)

file(GLOB BDPM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
add_executable(bdpm_bench ${BDPM_BENCH_SOURCES})
target_link_libraries(bdpm_bench PRIVATE bdpm_ref)
# Optional: the same rays through Embree 3 (Debian's libembree-dev), for the benchmark's comparison only.
find_package(embree 3 QUIET)
if(embree_FOUND)
  target_link_libraries(bdpm_bench PRIVATE embree)
  target_compile_definitions(bdpm_bench PRIVATE BDPM_WITH_EMBREE=1)
  message(STATUS "bdpm_bench: comparing with Embree ${embree_VERSION}")
else()
  message(STATUS "bdpm_bench: Embree 3 not found, the comparison with it is skipped")
endif()

# The readers of outside input as fuzz targets, shared by the mutation fuzz tests and the libFuzzer program.
add_library(bdpm_fuzz_targets STATIC ${CMAKE_SOURCE_DIR}/fuzz/fuzz_targets.cpp ${CMAKE_SOURCE_DIR}/fuzz/mutator.cpp)
target_link_libraries(bdpm_fuzz_targets PUBLIC bdpm_ref)
if(BDPM_FUZZ)
  add_executable(bdpm_fuzz ${CMAKE_SOURCE_DIR}/fuzz/libfuzzer_target.cpp)
  target_link_options(bdpm_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_libraries(bdpm_fuzz PRIVATE bdpm_fuzz_targets)
  add_executable(bdpm_fuzz_seeds ${CMAKE_SOURCE_DIR}/fuzz/write_seeds.cpp)
  target_link_libraries(bdpm_fuzz_seeds PRIVATE bdpm_fuzz_targets)
endif()

enable_testing()
file(GLOB BDPM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
add_executable(bdpm_tests ${BDPM_TEST_SOURCES})
target_link_libraries(bdpm_tests PRIVATE bdpm_ref bdpm_verify bdpm_fuzz_targets Catch2::Catch2)
# Catch2's single header parsed once, not in each of the test files (test_main.cpp defines the runner, so it
# includes the header itself).
target_precompile_headers(bdpm_tests PRIVATE <catch2/catch.hpp>)
set_source_files_properties(${CMAKE_SOURCE_DIR}/tests/test_main.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
target_compile_definitions(bdpm_tests PRIVATE BDPM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  BDPM_BINARY_DIR="${CMAKE_BINARY_DIR}")
if(BDPM_MPI)
  target_compile_definitions(bdpm_tests PRIVATE BDPM_MPIEXEC="${BDPM_MPIEXEC}")
endif()
add_dependencies(bdpm_tests bdpm bdpm-verify)
include(Catch)
if(BDPM_SANITIZE)
  # Under the sanitizers (3-10x slower) the statistical convergence tests, which render thousands of
  # iterations to reach their tolerances, stay with the normal build: [analytic] (the closed sphere), [bias]
  # (BDPM against the path tracer), [prediction] (formula (D) against measured noise). Their code paths run
  # under the sanitizers in the short render, determinism and command-line tests. [ci] is the timed gate.
  # A single allocation above 2 GiB aborts (no test needs one): what bounds the fuzz tests' allocations here,
  # where AddressSanitizer owns operator new and the allocation probe cannot count. [resident] compares the
  # memory estimate with the measured peak resident memory, which ASan's shadow and redzones inflate. [edge]
  # judges every claim at the edge of its band on three noise seeds (66 judgements, a third of the
  # sanitizers' time): the same judging code runs under the sanitizers once per claim in the tests that break
  # each claim.
  catch_discover_tests(bdpm_tests TEST_SPEC "~[ci]~[analytic]~[bias]~[prediction]~[resident]~[edge]"
    PROPERTIES ENVIRONMENT "ASAN_OPTIONS=max_allocation_size_mb=2048")
else()
  # The verifier's ci profile measures iteration times, so it runs alone (RUN_SERIAL): the CI gate.
  catch_discover_tests(bdpm_tests TEST_SPEC "~[ci]")
  add_test(NAME verify_ci_profile COMMAND bdpm_tests "[ci]")
  set_tests_properties(verify_ci_profile PROPERTIES RUN_SERIAL TRUE
    TIMEOUT 900)
endif()
