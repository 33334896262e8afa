// `bdpm-verify report`: OUT/report.html (images as base64 PNG, plots as inline SVG, every measured point with
// its error bar) and OUT/error_vs_time.json, for outs[0] = OUT. With further runs of the same experiment
// (the second look, paper_notes.md 5.2) the verdicts are those of every run pooled, as `check` gives them;
// the maps and curves stay OUT's.
#pragma once

#include <string>
#include <vector>

namespace bdpm::verify {

void writeReport(const std::vector<std::string>& outs);

}  // namespace bdpm::verify
