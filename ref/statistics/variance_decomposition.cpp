#include "ref/statistics/variance_decomposition.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "ref/core/error.h"
#include "ref/io/json.h"

namespace bdpm {

double PixelIterationSums::meanLuminance() const {
    const double cellCount = static_cast<double>(lightPathCount) * static_cast<double>(cameraPathCount);
    return cellCount > 0 ? shift + sum / cellCount : 0.0;
}

void PixelPairCollector::reserve(size_t contributionCapacity, size_t cameraPathCapacity) {
    entries_.reserve(contributionCapacity);
    cameraPathSums_.reserve(cameraPathCapacity);
    cameraPathCells_.reserve(cameraPathCapacity);
    cameraPathConstants_.reserve(cameraPathCapacity);
    columnShift_.reserve(cameraPathCapacity);
}

void PixelPairCollector::beginPixel() {
    entries_.clear();
    cameraPathConstants_.clear();
    currentCameraPath_ = 0;
}

void PixelPairCollector::checkUse(int64_t lightPathCount, int64_t cameraPathCount) {
    if (cameraPathCount != static_cast<int64_t>(currentCameraPath_))
        throw std::logic_error(
            "PixelPairCollector: finishPixel with N_C = " + std::to_string(cameraPathCount) + " after " +
            std::to_string(currentCameraPath_) + " camera paths");
    if (!entries_.empty() && entries_.back().cameraPathIndex >= currentCameraPath_)
        throw std::logic_error("PixelPairCollector: contributions after the last endCameraPath()");
    if (lightPathCount < 0) throw std::logic_error("PixelPairCollector: negative N_L");
    for (const Entry& entry : entries_)
        if (static_cast<int64_t>(entry.lightPathIndex) >= lightPathCount)
            throw std::logic_error("PixelPairCollector: light path index " +
                                   std::to_string(entry.lightPathIndex) +
                                   " >= N_L = " + std::to_string(lightPathCount));
}

PixelIterationSums PixelPairCollector::finishPixel(int64_t lightPathCount, int64_t cameraPathCount) {
    checkUse(lightPathCount, cameraPathCount);
    // First pass: the pixel's own mean; its rounding is removed again by the T' terms of the estimators.
    double total = 0;
    for (const Entry& entry : entries_) total += entry.value;
    for (double constant : cameraPathConstants_) total += static_cast<double>(lightPathCount) * constant;
    const double cellCount = static_cast<double>(lightPathCount) * static_cast<double>(cameraPathCount);
    return reduce(lightPathCount, cameraPathCount, cellCount > 0 ? total / cellCount : 0.0);
}

PixelIterationSums PixelPairCollector::finishPixel(int64_t lightPathCount, int64_t cameraPathCount,
                                                   double shift) {
    checkUse(lightPathCount, cameraPathCount);
    return reduce(lightPathCount, cameraPathCount, shift);
}

PixelIterationSums PixelPairCollector::reduce(int64_t lightPathCount, int64_t cameraPathCount, double shift) {
    const double lightCount = static_cast<double>(lightPathCount);

    // Group by cell (i, j), i major: in place, so no allocation.
    std::sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) {
        return a.lightPathIndex != b.lightPathIndex ? a.lightPathIndex < b.lightPathIndex
                                                    : a.cameraPathIndex < b.cameraPathIndex;
    });
    cameraPathSums_.assign(static_cast<size_t>(cameraPathCount), 0.0);
    cameraPathCells_.assign(static_cast<size_t>(cameraPathCount), 0);
    // G_ij = F'_ij + a_j - m = F'_ij - m_j: the constants a_j become per-column shifts m_j = m - a_j.
    columnShift_.assign(static_cast<size_t>(cameraPathCount), shift);
    for (size_t j = 0; j < cameraPathConstants_.size(); ++j) columnShift_[j] -= cameraPathConstants_[j];
    double columnShiftSum = 0;  // M = sum_j m_j, the row sum of G over an empty row
    for (double columnShift : columnShift_) columnShiftSum += columnShift;

    PixelIterationSums sums;
    sums.lightPathCount = lightPathCount;
    sums.cameraPathCount = cameraPathCount;
    sums.shift = shift;
    size_t k = 0;
    while (k < entries_.size()) {
        // One light path i: its cells, each the sum of the contributions with the same (i, j).
        const uint32_t lightPath = entries_[k].lightPathIndex;
        double rowSum = 0, rowCellShifts = 0;
        int64_t rowCells = 0;
        while (k < entries_.size() && entries_[k].lightPathIndex == lightPath) {
            const uint32_t cameraPath = entries_[k].cameraPathIndex;
            double cell = 0;
            for (; k < entries_.size() && entries_[k].lightPathIndex == lightPath &&
                   entries_[k].cameraPathIndex == cameraPath;
                 ++k)
                cell += entries_[k].value;
            const double shifted = cell - columnShift_[cameraPath];
            sums.sumSquares += shifted * shifted;
            rowSum += shifted;
            rowCellShifts += columnShift_[cameraPath];
            ++rowCells;
            cameraPathSums_[cameraPath] += shifted;
            ++cameraPathCells_[cameraPath];
        }
        // The row's empty cells are G = -m_j each.
        const double rowShifted = rowSum - (columnShiftSum - rowCellShifts);
        sums.lightPathSquares += rowShifted * rowShifted;
        sums.nonzeroCells += rowCells;
        ++sums.lightPathsWithCells;
    }
    // Empty rows: R2' += (N_L - rows) M^2.
    sums.lightPathSquares +=
        (lightCount - static_cast<double>(sums.lightPathsWithCells)) * columnShiftSum * columnShiftSum;
    // Columns: Q' += (N_L - cells_j) m_j^2 for the empty cells; s'_j = sum over cells of G - (N_L - cells_j)
    // m_j; T' = sum_j s'_j stays a sum of small terms.
    for (size_t j = 0; j < cameraPathSums_.size(); ++j) {
        const double emptyCells = lightCount - static_cast<double>(cameraPathCells_[j]);
        sums.sumSquares += emptyCells * columnShift_[j] * columnShift_[j];
        const double columnShifted = cameraPathSums_[j] - emptyCells * columnShift_[j];
        sums.cameraPathSquares += columnShifted * columnShifted;
        sums.sum += columnShifted;
    }
    return sums;
}

VarianceTerms estimateVarianceTerms(const PixelIterationSums& sums) {
    VarianceTerms terms;
    terms.meanLuminance = sums.meanLuminance();
    terms.hasLuminance = sums.lightPathCount >= 1 && sums.cameraPathCount >= 1;
    if (sums.lightPathCount < 2 || sums.cameraPathCount < 2) return terms;
    terms.estimable = true;
    const double a = static_cast<double>(sums.lightPathCount);
    const double b = static_cast<double>(sums.cameraPathCount);
    const double n = a * b;

    // Sums of squared deviations of two-way ANOVA; each is >= 0 exactly, so rounding below 0 is clipped.
    // [paper_notes.md 3.4] Q, S2, R2, T enter only through these; T'^2/n is O(variance) because the shift ~
    // the mean.
    const double meanOffsetSquares = sums.sum * sums.sum / n;
    const double totalSS = std::max(0.0, sums.sumSquares - meanOffsetSquares);  // sum (F_ij - Fbar)^2
    const double lightSS =
        std::max(0.0, sums.lightPathSquares / b - meanOffsetSquares);  // b sum_i (Fbar_i. - Fbar)^2
    const double cameraSS =
        std::max(0.0, sums.cameraPathSquares / a - meanOffsetSquares);  // a sum_j (Fbar_.j - Fbar)^2
    const double residualSS = std::max(0.0, totalSS - lightSS - cameraSS);
    const double lightMS = lightSS / (a - 1);
    const double cameraMS = cameraSS / (b - 1);
    const double residualMS = residualSS / ((a - 1) * (b - 1));

    // [paper_notes.md 3.2] the four unbiased moment estimators, combined as in 2.1, reduce exactly to (3.3):
    terms.lightTerm = (lightMS - residualMS) / b;    // C = <<F>_C^2>_L - <<F>>^2
    terms.cameraTerm = (cameraMS - residualMS) / a;  // B = <<F>_L^2>_C - <<F>>^2
    terms.exactA = residualMS;                       // A = V - B - C
    // V = <<F^2>> - <<F>>^2 as a sum of non-negative terms (the last coefficient is >= 0 for a, b >= 2).
    terms.pairVariance = lightMS / b + cameraMS / a + residualMS * (((a - 1) * (b - 1) - 1) / n);
    return terms;
}

void PixelVarianceStats::add(const VarianceTerms& terms) {
    if (!terms.hasLuminance) return;
    luminance.add(terms.meanLuminance);
    if (!terms.estimable) return;
    pairVariance.add(terms.pairVariance);
    cameraTerm.add(terms.cameraTerm);
    lightTerm.add(terms.lightTerm);
    exactA.add(terms.exactA);
    negativePairVariance += terms.pairVariance < 0;
    negativeCameraTerm += terms.cameraTerm < 0;
    negativeLightTerm += terms.lightTerm < 0;
}

void PixelVarianceStats::merge(const PixelVarianceStats& other) {
    luminance.merge(other.luminance);
    pairVariance.merge(other.pairVariance);
    cameraTerm.merge(other.cameraTerm);
    lightTerm.merge(other.lightTerm);
    exactA.merge(other.exactA);
    negativePairVariance += other.negativePairVariance;
    negativeCameraTerm += other.negativeCameraTerm;
    negativeLightTerm += other.negativeLightTerm;
}

VarianceAccumulator::VarianceAccumulator(int width, int height, int64_t lightPathCount,
                                         int64_t cameraPathCount)
    : width_(width), height_(height), lightPathCount_(lightPathCount), cameraPathCount_(cameraPathCount) {
    if (width <= 0 || height <= 0 || lightPathCount < 0 || cameraPathCount < 0)
        throw std::invalid_argument("VarianceAccumulator: bad size or path counts");
    pixels_.resize(static_cast<size_t>(width) * static_cast<size_t>(height));
}

size_t VarianceAccumulator::index(int x, int y) const {
    if (x < 0 || y < 0 || x >= width_ || y >= height_)
        throw std::out_of_range("VarianceAccumulator: pixel (" + std::to_string(x) + ", " +
                                std::to_string(y) + ") outside " + std::to_string(width_) + " x " +
                                std::to_string(height_));
    return static_cast<size_t>(y) * static_cast<size_t>(width_) + static_cast<size_t>(x);
}

void VarianceAccumulator::addPixel(int x, int y, const VarianceTerms& terms) {
    pixels_[index(x, y)].add(terms);
}

const PixelVarianceStats& VarianceAccumulator::pixel(int x, int y) const { return pixels_[index(x, y)]; }

void VarianceAccumulator::merge(const VarianceAccumulator& other) {
    if (other.width_ != width_ || other.height_ != height_ || other.lightPathCount_ != lightPathCount_ ||
        other.cameraPathCount_ != cameraPathCount_)
        throw std::invalid_argument("VarianceAccumulator: merging states of different images or path counts");
    for (size_t k = 0; k < pixels_.size(); ++k) pixels_[k].merge(other.pixels_[k]);
    iterationCount_ += other.iterationCount_;
}

NegativeEstimateCounts VarianceAccumulator::negativeEstimates() const {
    NegativeEstimateCounts counts;
    for (const PixelVarianceStats& stats : pixels_) {
        counts.pairVariance += stats.negativePairVariance;
        counts.cameraTerm += stats.negativeCameraTerm;
        counts.lightTerm += stats.negativeLightTerm;
    }
    return counts;
}

NegativeEstimateCounts VarianceAccumulator::negativeMeans() const {
    NegativeEstimateCounts counts;
    for (const PixelVarianceStats& stats : pixels_) {
        counts.pairVariance += stats.pairVariance.mean() < 0;
        counts.cameraTerm += stats.cameraTerm.mean() < 0;
        counts.lightTerm += stats.lightTerm.mean() < 0;
    }
    return counts;
}

namespace {

constexpr char kMagic[8] = {'B', 'D', 'P', 'M', 'V', 'B', 'C', '\0'};
constexpr size_t kHeaderBytes = 8 + 3 * 4 + 3 * 8;
constexpr size_t kDoublesPerPixel = 5 * 3 + 3;

void putUnsigned(std::string& out, uint64_t value, int bytes) {
    for (int k = 0; k < bytes; ++k) out.push_back(static_cast<char>((value >> (8 * k)) & 0xffu));
}

void putDouble(std::string& out, double value) {
    uint64_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    putUnsigned(out, bits, 8);
}

void putStats(std::string& out, const RunningStats& stats) {
    putDouble(out, static_cast<double>(stats.count()));
    putDouble(out, stats.mean());
    putDouble(out, stats.sumSquaredDeviations());
}

// Reads little-endian fields from the file's bytes; the size is checked before any read.
class ByteReader {
public:
    explicit ByteReader(const std::string& bytes) : bytes_(bytes) {}
    uint64_t unsignedValue(int byteCount) {
        uint64_t value = 0;
        for (int k = 0; k < byteCount; ++k)
            value |= static_cast<uint64_t>(static_cast<unsigned char>(bytes_[offset_ + k])) << (8 * k);
        offset_ += static_cast<size_t>(byteCount);
        return value;
    }
    double doubleValue() {
        const uint64_t bits = unsignedValue(8);
        double value;
        std::memcpy(&value, &bits, sizeof value);
        return value;
    }

private:
    const std::string& bytes_;
    size_t offset_ = 0;
};

// A count stored as a double: a non-negative integer below 2^53.
int64_t countFromDouble(double value, const std::string& path, const std::string& what) {
    if (!(value >= 0 && value <= 0x1.0p53 && value == std::floor(value)))
        throw InputError(path, 0, "impossible " + what + " " + std::to_string(value));
    return static_cast<int64_t>(value);
}

RunningStats readStats(ByteReader& reader, const std::string& path, size_t pixelIndex) {
    const double count = reader.doubleValue();
    const double mean = reader.doubleValue();
    const double m2 = reader.doubleValue();
    try {
        return RunningStats::fromState(countFromDouble(count, path, "count"), mean, m2);
    } catch (const std::invalid_argument&) {
        throw InputError(path, 0, "impossible statistics state at pixel " + std::to_string(pixelIndex));
    }
}

}  // namespace

uint64_t VarianceAccumulator::fileBytes(uint64_t width, uint64_t height) {
    return kHeaderBytes + width * height * kDoublesPerPixel * 8;
}

void VarianceAccumulator::save(const std::string& path) const { writeFileAtomic(path, toBytes()); }

std::string VarianceAccumulator::toBytes() const {
    std::string out;
    out.reserve(kHeaderBytes + pixels_.size() * kDoublesPerPixel * 8);
    out.append(kMagic, sizeof kMagic);
    putUnsigned(out, kFileVersion, 4);
    putUnsigned(out, static_cast<uint64_t>(width_), 4);
    putUnsigned(out, static_cast<uint64_t>(height_), 4);
    putUnsigned(out, static_cast<uint64_t>(lightPathCount_), 8);
    putUnsigned(out, static_cast<uint64_t>(cameraPathCount_), 8);
    putUnsigned(out, static_cast<uint64_t>(iterationCount_), 8);
    for (const PixelVarianceStats& stats : pixels_) {
        putStats(out, stats.luminance);
        putStats(out, stats.pairVariance);
        putStats(out, stats.cameraTerm);
        putStats(out, stats.lightTerm);
        putStats(out, stats.exactA);
        putDouble(out, static_cast<double>(stats.negativePairVariance));
        putDouble(out, static_cast<double>(stats.negativeCameraTerm));
        putDouble(out, static_cast<double>(stats.negativeLightTerm));
    }
    return out;
}

VarianceAccumulator VarianceAccumulator::load(const std::string& path) {
    std::ifstream file(path, std::ios::binary);
    if (!file) throw InputError(path, 0, "cannot open the variance state file");
    return fromBytes(std::string(std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()),
                     path);
}

VarianceAccumulator VarianceAccumulator::fromBytes(const std::string& bytes, const std::string& path) {
    if (bytes.size() < kHeaderBytes)
        throw InputError(path, 0,
                         "file of " + std::to_string(bytes.size()) + " bytes is shorter than the header");
    if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
        throw InputError(path, 0, "bad magic: not a variance state file");
    ByteReader reader(bytes);
    reader.unsignedValue(8);
    const uint64_t version = reader.unsignedValue(4);
    if (version != kFileVersion)
        throw InputError(path, 0,
                         "unsupported version " + std::to_string(version) + " (expected " +
                             std::to_string(kFileVersion) + ")");
    const uint64_t width = reader.unsignedValue(4);
    const uint64_t height = reader.unsignedValue(4);
    const int64_t lightPathCount = static_cast<int64_t>(reader.unsignedValue(8));
    const int64_t cameraPathCount = static_cast<int64_t>(reader.unsignedValue(8));
    const int64_t iterationCount = static_cast<int64_t>(reader.unsignedValue(8));
    if (width == 0 || height == 0 || width > (1u << 20) || height > (1u << 20))
        throw InputError(path, 0, "bad image size " + std::to_string(width) + " x " + std::to_string(height));
    if (lightPathCount < 0 || cameraPathCount < 0 || iterationCount < 0)
        throw InputError(path, 0, "negative N_L, N_C or iteration count");
    const uint64_t expected = fileBytes(width, height);
    if (bytes.size() != expected)
        throw InputError(path, 0,
                         "file has " + std::to_string(bytes.size()) + " bytes, expected " +
                             std::to_string(expected) + " for " + std::to_string(width) + " x " +
                             std::to_string(height));

    VarianceAccumulator state(static_cast<int>(width), static_cast<int>(height), lightPathCount,
                              cameraPathCount);
    state.iterationCount_ = iterationCount;
    for (size_t k = 0; k < state.pixels_.size(); ++k) {
        PixelVarianceStats& stats = state.pixels_[k];
        stats.luminance = readStats(reader, path, k);
        stats.pairVariance = readStats(reader, path, k);
        stats.cameraTerm = readStats(reader, path, k);
        stats.lightTerm = readStats(reader, path, k);
        stats.exactA = readStats(reader, path, k);
        stats.negativePairVariance = countFromDouble(reader.doubleValue(), path, "negative count");
        stats.negativeCameraTerm = countFromDouble(reader.doubleValue(), path, "negative count");
        stats.negativeLightTerm = countFromDouble(reader.doubleValue(), path, "negative count");
    }
    return state;
}

}  // namespace bdpm
