#include "ref/io/run_outputs.h"

#include "ref/core/process_memory.h"
#include "ref/io/png_writer.h"
#include "ref/io/run_schema.h"

namespace bdpm {

double imageMean(const std::vector<double>& values) {
    double sum = 0;
    for (double value : values) sum += value;
    return values.empty() ? 0.0 : sum / static_cast<double>(values.size());
}

Json regionMeans(const std::vector<std::string>& objectNames, const std::vector<int>& objectOfPixel,
                 const std::vector<double>& values) {
    std::vector<double> sums(objectNames.size(), 0.0);
    std::vector<long long> counts(objectNames.size(), 0);
    for (size_t p = 0; p < values.size(); ++p) {
        if (objectOfPixel[p] < 0) continue;
        sums[objectOfPixel[p]] += values[p];
        ++counts[objectOfPixel[p]];
    }
    Json regions = Json::object();
    for (size_t k = 0; k < objectNames.size(); ++k)
        if (counts[k] > 0) regions[objectNames[k]] = sums[k] / static_cast<double>(counts[k]);
    return regions;
}

void addChannel(ExrImage& image, const std::string& name, const std::vector<double>& values) {
    image.channels[name].assign(values.begin(), values.end());
}

void addRegionLabels(ExrImage& image, Json& summary, const std::vector<std::string>& objectNames,
                     const std::vector<int>& objectOfPixel) {
    image.channels[run_schema::channel::kObjectId].assign(objectOfPixel.begin(), objectOfPixel.end());
    Json names = Json::array();
    for (const std::string& name : objectNames) names.push(name);
    summary[run_schema::key::kObjects] = names;
    image.attributes["bdpm.objects"] = names.dump(0);
}

void writeSummary(const std::string& path, const Json& summary) {
    using namespace run_schema::key;
    if (!summary.contains(kMemory)) {
        writeFileAtomic(path, summary.dump() + "\n");
        return;
    }
    Json withPeak = summary;
    withPeak[kMemory][kPeakResidentBytes] = peakResidentBytes();
    writeFileAtomic(path, withPeak.dump() + "\n");
}

void writeRunOutputs(const std::string& dir, const std::string& exrName, const std::string& pngName,
                     const std::string& jsonName, const ExrImage& image, const std::string& previewChannel,
                     const Json& summary) {
    writeExr(dir + "/" + exrName, image);
    writePng(dir + "/" + pngName, image.width, image.height, 1,
             toneMapPreview(image.channels.at(previewChannel)));
    writeSummary(dir + "/" + jsonName, summary);
}

}  // namespace bdpm
