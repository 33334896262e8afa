// `bdpm-verify report`: OUT/report.html (images as base64 PNG, plots as inline SVG, every measured point with
// its error bar) and OUT/error_vs_time.json.
#pragma once

#include <string>

namespace bdpm::verify {

void writeReport(const std::string& out);

}  // namespace bdpm::verify
