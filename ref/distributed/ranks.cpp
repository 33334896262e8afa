#include "ref/distributed/ranks.h"

#include <unistd.h>

#include <cstdlib>
#include <limits>
#include <stdexcept>

#if BDPM_MPI
#include <mpi.h>
#endif

namespace bdpm {

namespace {

Ranks& worldRanks() {
    static Ranks ranks;
    return ranks;
}

}  // namespace

const Ranks& Ranks::world() { return worldRanks(); }

IterationShare iterationShare(long long first, long long end, int rank, int size) {
    IterationShare share;
    share.first =
        first + ((rank - first) % size + size) % size;  // the first i >= first with i mod size = rank
    share.stride = size;
    share.count = end > share.first ? (end - share.first + size - 1) / size : 0;
    return share;
}

#if BDPM_MPI

bool Ranks::built() { return true; }

std::string Ranks::host() {
    char name[MPI_MAX_PROCESSOR_NAME] = {};
    int length = 0;
    MPI_Get_processor_name(name, &length);
    return std::string(name, static_cast<size_t>(length));
}

RanksSession::RanksSession(int& argc, char**& argv) {
    // The workers render; only the main thread calls MPI.
    int provided = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &worldRanks().rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &worldRanks().size_);
}

RanksSession::~RanksSession() { MPI_Finalize(); }

std::vector<std::string> Ranks::gather(const std::string& mine) const {
    if (size_ == 1) return {mine};
    // MPI counts are ints: a rank's part above 2 GiB (an image of some 10^8 pixels) is refused by name.
    if (mine.size() > static_cast<size_t>(std::numeric_limits<int>::max()))
        throw std::runtime_error("MPI: a rank's sums exceed 2 GiB, more than one message can carry");
    const int bytes = static_cast<int>(mine.size());
    std::vector<int> sizes(isRoot() ? size_ : 0), offsets(isRoot() ? size_ : 0);
    MPI_Gather(&bytes, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::string all;
    if (isRoot()) {
        long long total = 0;
        for (int r = 0; r < size_; ++r) offsets[r] = static_cast<int>(total), total += sizes[r];
        if (total > std::numeric_limits<int>::max())
            throw std::runtime_error("MPI: the ranks' sums exceed 2 GiB, more than one message can carry");
        all.resize(static_cast<size_t>(total));
    }
    MPI_Gatherv(mine.data(), bytes, MPI_CHAR, all.data(), sizes.data(), offsets.data(), MPI_CHAR, 0,
                MPI_COMM_WORLD);
    std::vector<std::string> parts;
    for (int r = 0; isRoot() && r < size_; ++r) parts.push_back(all.substr(offsets[r], sizes[r]));
    return parts;
}

std::string Ranks::broadcast(const std::string& fromRoot) const {
    if (size_ == 1) return fromRoot;
    long long bytes = isRoot() ? static_cast<long long>(fromRoot.size()) : 0;
    MPI_Bcast(&bytes, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    if (bytes > std::numeric_limits<int>::max())
        throw std::runtime_error("MPI: a broadcast above 2 GiB, more than one message can carry");
    std::string text = isRoot() ? fromRoot : std::string(static_cast<size_t>(bytes), '\0');
    MPI_Bcast(text.data(), static_cast<int>(bytes), MPI_CHAR, 0, MPI_COMM_WORLD);
    return text;
}

bool Ranks::any(bool mine) const {
    if (size_ == 1) return mine;
    int in = mine ? 1 : 0, out = 0;
    MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
    return out != 0;
}

void Ranks::abort(int status) const {
    if (size_ > 1) MPI_Abort(MPI_COMM_WORLD, status);
    std::exit(status);
}

#else

bool Ranks::built() { return false; }

std::string Ranks::host() {
    char name[256] = {};
    gethostname(name, sizeof name - 1);
    return name;
}

RanksSession::RanksSession(int&, char**&) {}
RanksSession::~RanksSession() = default;

std::vector<std::string> Ranks::gather(const std::string& mine) const { return {mine}; }
std::string Ranks::broadcast(const std::string& fromRoot) const { return fromRoot; }
bool Ranks::any(bool mine) const { return mine; }
void Ranks::abort(int status) const { std::exit(status); }

#endif

}  // namespace bdpm
