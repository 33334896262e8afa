// `make bench`: bdpm_bench [REPO_ROOT] [bvh|render|decomposition|cores]...
#include <cstdio>
#include <string>

#include "bench/bench.h"

int main(int argc, char** argv) {
    bdpm::bench::BenchContext context;
    context.sourceDir = argc >= 2 ? argv[1] : ".";
    // bdpm sits beside bdpm_bench.
    const std::string self = argv[0];
    context.binaryDir = self.find('/') == std::string::npos ? "." : self.substr(0, self.rfind('/'));
    const auto wanted = [&](const char* name) {
        if (argc <= 2) return true;
        for (int k = 2; k < argc; ++k)
            if (name == std::string(argv[k])) return true;
        return false;
    };
    try {
        if (wanted("bvh")) bdpm::bench::benchBvh(context);
        if (wanted("render")) bdpm::bench::benchRender(context);
        if (wanted("decomposition")) bdpm::bench::benchDecomposition(context);
        if (wanted("cores")) bdpm::bench::benchCores(context);
    } catch (const std::exception& error) {
        std::fprintf(stderr, "bdpm_bench: %s\n", error.what());
        return 1;
    }
    return 0;
}
