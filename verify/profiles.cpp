#include "verify/profiles.h"

#include "ref/core/error.h"

namespace bdpm::verify {

const std::vector<Profile>& profileTable() {
    static const std::vector<Profile> table = [] {
        // ci: 64x64, one radius, about 3 minutes on 2 cores; the CI gate.
        Profile ci;
        ci.name = "ci";
        ci.radii = {0.0083};
        // default: 128x128, both radii, what `make run` runs.
        Profile standard = ci;
        standard.name = "default";
        standard.width = standard.height = 128;
        standard.radii = {0.0083, 0.0015};
        standard.estimateIterations = 480;
        standard.estimateCameraPaths = 8;
        standard.timingIterations = 16;
        standard.memberCpuSeconds = 12;
        standard.convergedCpuSeconds = 120;
        // paper: the paper's 256x256 with long estimates; hours on 2 cores.
        Profile paper = standard;
        paper.name = "paper";
        paper.width = paper.height = 256;
        paper.estimateIterations = 2560;
        paper.timingIterations = 32;
        paper.memberCpuSeconds = 240;
        paper.convergedCpuSeconds = 2400;
        paper.referenceSamples = 8192;
        return std::vector<Profile>{ci, standard, paper};
    }();
    return table;
}

Profile profileByName(const std::string& name) {
    for (const Profile& profile : profileTable())
        if (profile.name == name) return profile;
    throw InputError("--profile", 0, "unknown profile '" + name + "' (ci, default, paper)");
}

}  // namespace bdpm::verify
