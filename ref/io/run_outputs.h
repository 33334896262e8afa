// Pieces of every command's outputs: maps as EXR channels, image and region means, the region labels, and
// the EXR + PNG preview + JSON summary written together.
#pragma once

#include <string>
#include <vector>

#include "ref/io/exr_io.h"
#include "ref/io/json.h"

namespace bdpm {

// Mean over all values (0 for none).
double imageMean(const std::vector<double>& values);
// JSON object: object name -> mean of values over the pixels whose first hit is that object (objectOfPixel
// holds indices into objectNames, -1 for none); objects without pixels are left out.
Json regionMeans(const std::vector<std::string>& objectNames, const std::vector<int>& objectOfPixel,
                 const std::vector<double>& values);

// Stores a map as a float channel.
void addChannel(ExrImage& image, const std::string& name, const std::vector<double>& values);
// The region labels: channel object_id, the names as summary["objects"] and as the EXR attribute
// bdpm.objects.
void addRegionLabels(ExrImage& image, Json& summary, const std::vector<std::string>& objectNames,
                     const std::vector<int>& objectOfPixel);

// Writes the summary to path atomically; a summary with a "memory" entry gets the process's peak resident
// bytes so far in it (run_schema::key::kPeakResidentBytes).
void writeSummary(const std::string& path, const Json& summary);
// Writes dir/exrName, dir/pngName (a tone-mapped preview of previewChannel) and dir/jsonName (writeSummary),
// each atomically.
void writeRunOutputs(const std::string& dir, const std::string& exrName, const std::string& pngName,
                     const std::string& jsonName, const ExrImage& image, const std::string& previewChannel,
                     const Json& summary);

}  // namespace bdpm
