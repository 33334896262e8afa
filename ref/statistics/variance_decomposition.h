// Per-pixel estimation of the noise terms V, B, C of one BDPM iteration (paper_notes.md sections 2.2 and 3)
// from the sparse N_L x N_C matrix F_ij, and their accumulation over iterations with save, load and merge.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ref/statistics/running_stats.h"

namespace bdpm {

// The four sums of paper_notes.md 3.2 over the full N_L x N_C matrix (zeros included) of G_ij = F_ij - shift.
// V, B, C do not depend on the shift; a shift close to the pixel mean keeps every sum O(variance).
struct PixelIterationSums {
    int64_t lightPathCount = 0;    // N_L
    int64_t cameraPathCount = 0;   // N_C(p)
    double shift = 0;              // m
    double sum = 0;                // T'  = sum_ij G_ij
    double sumSquares = 0;         // Q'  = sum_ij G_ij^2
    double cameraPathSquares = 0;  // S2' = sum_j (sum_i G_ij)^2
    double lightPathSquares = 0;   // R2' = sum_i (sum_j G_ij)^2
    int64_t nonzeroCells = 0;      // distinct (i, j) that received a contribution
    int64_t lightPathsWithCells = 0;

    // I(p) = T / (N_L N_C), the pixel estimate of the iteration.
    double meanLuminance() const;
};

// Gathers the (light path i, contribution f) pairs of one pixel, camera path by camera path, and reduces them
// to PixelIterationSums. One collector per thread; after reserve() (or the first pixels) the steady state
// allocates nothing: memory is bounded by the largest number of pairs found for one pixel.
class PixelPairCollector {
public:
    // Bytes one (light path, camera path, value) pair takes.
    static constexpr size_t kContributionBytes = 16;

    void reserve(size_t contributionCapacity, size_t cameraPathCapacity);

    void beginPixel();
    // Adds f to F_ij of the current camera path j; the same i may occur any number of times.
    void addContribution(uint32_t lightPathIndex, double value) {
        entries_.push_back({lightPathIndex, currentCameraPath_, value});
    }
    // Adds a to every F_ij of the current camera path j, i = 0..N_L-1: a term that does not depend on the
    // light path, such as direct light by a shadow ray. The column stays sparse: a_j enters as a per-column
    // shift.
    void addToCameraPath(double value) {
        cameraPathConstants_.resize(currentCameraPath_ + 1, 0.0);
        cameraPathConstants_[currentCameraPath_] += value;
    }
    // Closes camera path j (also one without contributions: its column of zeros counts).
    void endCameraPath() { ++currentCameraPath_; }

    int64_t cameraPathsEnded() const { return currentCameraPath_; }
    size_t contributionCount() const { return entries_.size(); }

    // Reduces the pixel (which stays collected until the next beginPixel(), so it may be reduced again with
    // another shift) with the given shift (e.g. the running mean of the pixel from earlier iterations).
    // Throws std::logic_error if cameraPathCount differs from the camera paths ended, if contributions follow
    // the last endCameraPath(), or if a light path index is >= lightPathCount.
    PixelIterationSums finishPixel(int64_t lightPathCount, int64_t cameraPathCount, double shift);
    // The same with the pixel's own mean of this iteration as the shift (corrected two-pass): the most
    // accurate choice, recommended.
    PixelIterationSums finishPixel(int64_t lightPathCount, int64_t cameraPathCount);

private:
    struct Entry {
        uint32_t lightPathIndex;
        uint32_t cameraPathIndex;
        double value;
    };
    static_assert(sizeof(Entry) == kContributionBytes);
    void checkUse(int64_t lightPathCount, int64_t cameraPathCount);
    PixelIterationSums reduce(int64_t lightPathCount, int64_t cameraPathCount, double shift);

    std::vector<Entry> entries_;
    std::vector<double> cameraPathSums_;       // sum_i G_ij over the cells of column j
    std::vector<int64_t> cameraPathCells_;     // cells of column j that received a contribution
    std::vector<double> cameraPathConstants_;  // a_j added to every cell of column j
    std::vector<double> columnShift_;          // m_j = m - a_j
    uint32_t currentCameraPath_ = 0;
};

// The per-iteration estimates of one pixel. Only meanLuminance is defined when N_L < 2 or N_C < 2, and
// nothing when N_L or N_C is 0 (PixelVarianceStats::add then ignores the iteration).
struct VarianceTerms {
    bool hasLuminance = false;  // N_L >= 1 and N_C >= 1
    bool estimable = false;     // N_L >= 2 and N_C >= 2
    double meanLuminance = 0;   // I(p)
    double pairVariance = 0;    // V = <<F^2>> - <<F>>^2; never negative
    double cameraTerm = 0;      // B = <<F>_L^2>_C - <<F>>^2; may be negative where B ~ 0
    double lightTerm = 0;       // C = <<F>_C^2>_L - <<F>>^2; may be negative where C ~ 0
    double exactA = 0;          // A = V - B - C (the exact reading of (D')); never negative
};

// The unbiased estimators of paper_notes.md 3.2, arranged as two-way ANOVA mean squares of the shifted sums
// (derived in paper_notes.md 3.3-3.4): no difference of large uncentred moments is formed.
VarianceTerms estimateVarianceTerms(const PixelIterationSums& sums);

// Count, mean and M2 over iterations of every per-iteration estimate of one pixel.
struct PixelVarianceStats {
    RunningStats luminance;            // I(p): its variance over iterations is the measured noise D(p)
    RunningStats pairVariance;         // V
    RunningStats cameraTerm;           // B
    RunningStats lightTerm;            // C
    RunningStats exactA;               // V - B - C
    int64_t negativePairVariance = 0;  // iterations whose estimate was < 0
    int64_t negativeCameraTerm = 0;
    int64_t negativeLightTerm = 0;

    void add(const VarianceTerms& terms);
    void merge(const PixelVarianceStats& other);
};

struct NegativeEstimateCounts {
    int64_t pairVariance = 0;
    int64_t cameraTerm = 0;
    int64_t lightTerm = 0;
};

// The per-pixel statistics of an image over iterations. addPixel() on distinct pixels may run concurrently.
class VarianceAccumulator {
public:
    // cameraPathCount is the nominal N_C (0 when it varies per pixel); it labels the state and guards merges.
    VarianceAccumulator(int width, int height, int64_t lightPathCount, int64_t cameraPathCount);

    int width() const { return width_; }
    int height() const { return height_; }
    int64_t lightPathCount() const { return lightPathCount_; }
    int64_t cameraPathCount() const { return cameraPathCount_; }
    int64_t iterationCount() const { return iterationCount_; }

    void addPixel(int x, int y, const VarianceTerms& terms);
    // Counts one completed iteration of the whole image.
    void finishIteration() { ++iterationCount_; }

    const PixelVarianceStats& pixel(int x, int y) const;
    // A shift for the next iteration: the running mean luminance of the pixel (0 before any iteration).
    double shiftFor(int x, int y) const { return pixel(x, y).luminance.mean(); }

    // Afterwards *this holds the statistics of both runs (e.g. two seeds). Throws std::invalid_argument
    // if the size, N_L or nominal N_C differ.
    void merge(const VarianceAccumulator& other);

    // Negative per-iteration estimates, summed over pixels and iterations.
    NegativeEstimateCounts negativeEstimates() const;
    // Pixels whose mean over iterations is negative.
    NegativeEstimateCounts negativeMeans() const;

    // Binary little-endian file: magic "BDPMVBC\0", uint32 version, uint32 width, uint32 height,
    // int64 N_L, int64 N_C, int64 iterations, then per pixel (row-major) 18 doubles: count, mean, M2 of
    // luminance, V, B, C, A, then the three negative counts. Written atomically (temporary + rename).
    void save(const std::string& path) const;
    // The bytes save() writes.
    std::string toBytes() const;
    // Throws InputError naming the file on a missing file, bad magic, version, size or impossible state.
    static VarianceAccumulator load(const std::string& path);
    // The same for a file's bytes held in memory; path names them in messages.
    static VarianceAccumulator fromBytes(const std::string& bytes, const std::string& path);

    static constexpr uint32_t kFileVersion = 1;
    // The size of the file save() writes for a width x height image.
    static uint64_t fileBytes(uint64_t width, uint64_t height);

private:
    size_t index(int x, int y) const;

    int width_;
    int height_;
    int64_t lightPathCount_;
    int64_t cameraPathCount_;
    int64_t iterationCount_ = 0;
    std::vector<PixelVarianceStats> pixels_;
};

}  // namespace bdpm
