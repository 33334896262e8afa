// What every long-running command shares: the output folder, Ctrl-C, progress, and region labels.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "ref/camera/first_hit_objects.h"
#include "ref/io/exr_io.h"
#include "ref/io/json.h"

namespace bdpm::cli {

// Creates dir if needed, checks a file can be written there and locks it for this process
// (holdOutputFolderLock); throws InputError naming dir.
void prepareOutputFolder(const std::string& dir);

// Installs a SIGINT handler that only sets a flag; long loops poll interrupted() between iterations.
void installInterruptHandler();
bool interrupted();

// Progress on stderr, at most about once per second: done/total, elapsed, estimated remaining.
class Progress {
public:
    Progress(std::string label, long long total);
    void update(long long done);
    void finish(long long done);

private:
    std::string label_;
    long long total_;
    std::chrono::steady_clock::time_point start_, lastPrint_;
};

// JSON object: region name -> mean of values over the pixels whose first hit is that object.
Json regionMeans(const Scene& scene, const std::vector<int>& objectOfPixel,
                 const std::vector<double>& values);
// Mean over all pixels.
double imageMean(const std::vector<double>& values);

// Adds a double map as a FLOAT channel.
void addChannel(ExrImage& image, const std::string& name, const std::vector<double>& values);
// The region labels as an EXR channel and JSON list, shared by every output.
void addRegionLabels(ExrImage& image, Json& summary, const Scene& scene,
                     const std::vector<int>& objectOfPixel);

// Writes DIR/NAME.exr, DIR/NAME.png (preview of previewChannel) and DIR/NAME.json.
void writeRunOutputs(const std::string& dir, const std::string& name, const ExrImage& image,
                     const std::string& previewChannel, const Json& summary);

}  // namespace bdpm::cli
