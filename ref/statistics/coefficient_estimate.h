// `bdpm estimate` and `bdpm merge`: the per-pixel V, B, C of many iterations, their outputs (coeffs.exr,
// coeffs.json, coeffs.state), and the checks that let an estimate be continued or merged with another.
#pragma once

#include <string>
#include <vector>

#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/render/render_loop.h"
#include "ref/statistics/variance_decomposition.h"

namespace bdpm {

// coeffs.exr (run_schema::coefficientChannels(): V, B, C, A_exact, mean, variance, their standard errors,
// iterations, object_id) and coeffs.json (run_schema::coefficientJsonKeys(): image and region means,
// counts of negative estimates, the parameters, the iterations requested and the iteration records given).
struct CoefficientOutputs {
    ExrImage image;
    Json summary;
};
CoefficientOutputs coefficientOutputs(const VarianceAccumulator& accumulator,
                                      const std::vector<std::string>& objectNames,
                                      const std::vector<int>& objectOfPixel, const Json& parameters,
                                      const Json& iterationRecords, long long iterationsRequested,
                                      bool interrupted);
// Writes dir/coeffs.exr, coeffs.png, coeffs.json and then the accumulator as coeffs.state: the state is the
// checkpoint a resume continues from, so it goes last, and a run killed between the files leaves a state
// that is at most as new as the summary (estimateToResume keeps the summary's records up to the state's).
void writeCoefficientOutputs(const std::string& dir, const VarianceAccumulator& accumulator,
                             const CoefficientOutputs& outputs);

// Throws InputError naming `what` and the first parameter (scene, size, R, N_L, BDD, direct light) in
// which two estimates' parameters differ: they would not estimate the same V, B, C.
void checkSameEstimate(const Json& expected, const Json& actual, const std::string& what);

// An estimate read back from its folder.
struct SavedEstimate {
    VarianceAccumulator accumulator;
    Json parameters;
    Json iterationRecords;
    long long ranks = 1;  // the most MPI ranks any part of it was rendered on (coeffs.json "ranks")
};
// The estimate in dir, to be continued with `parameters` (those of the new run): they must be the same
// estimate with the same seed and N_C. Throws InputError naming the file otherwise. The records are those
// of the state's iterations.
SavedEstimate estimateToResume(const std::string& dir, const Json& parameters);
// Whether dir holds an estimate to resume (its coeffs.state).
bool hasSavedEstimate(const std::string& dir);
// The iterations the estimate in dir was asked for (coeffs.json's iterations_requested), 0 if unknown.
long long requestedIterationsOf(const std::string& dir);
// The sums of the estimates in folders (at least two), made with different seeds: parameters of the first
// with "seed" the list of seeds, records concatenated. Throws InputError naming the folder of an
// incompatible estimate or of a seed already merged (the same random numbers would count twice).
SavedEstimate mergeEstimates(const std::vector<std::string>& folders);

}  // namespace bdpm
