// The processes of one run. Built with -DBDPM_MPI=ON and started by `mpirun -n K`, a run has K ranks that
// split the iterations of an estimate or a render (iteration i on rank i mod K, so its random numbers are
// those of a one-process run) and meet only to send their sums to rank 0, or (bdpm timing) each measure their
// own machine; otherwise it has one rank and every call below is trivial. paper_notes.md section 7, "Many
// machines".
#pragma once

#include <string>
#include <vector>

namespace bdpm {

class Ranks {
public:
    // The ranks of this process's run (one without MPI, or before RanksSession began).
    static const Ranks& world();

    int rank() const { return rank_; }
    int size() const { return size_; }
    bool isRoot() const { return rank_ == 0; }
    // Whether the program was built with MPI (whatever the number of ranks).
    static bool built();
    // The name of the machine this rank runs on: MPI_Get_processor_name, or gethostname without MPI.
    static std::string host();

    // Rank 0 receives every rank's bytes, in rank order; the other ranks receive an empty list.
    std::vector<std::string> gather(const std::string& mine) const;
    // Every rank receives rank 0's bytes (what the others pass is ignored).
    std::string broadcast(const std::string& fromRoot) const;
    // True on every rank when any rank passes true.
    bool any(bool mine) const;
    // Ends every rank of the run with status (MPI_Abort): what an error on one rank must do, since the
    // others would wait for it forever. Without MPI, std::exit(status).
    [[noreturn]] void abort(int status) const;

private:
    friend class RanksSession;
    int rank_ = 0;
    int size_ = 1;
};

// MPI_Init for the program's lifetime (main holds one), MPI_Finalize when it ends; nothing without MPI.
class RanksSession {
public:
    RanksSession(int& argc, char**& argv);
    ~RanksSession();
    RanksSession(const RanksSession&) = delete;
    RanksSession& operator=(const RanksSession&) = delete;
};

// The iterations of [first, end) that rank `rank` of `size` renders: those i with i mod size = rank.
struct IterationShare {
    long long first = 0;  // the rank's first iteration
    long long count = 0;  // how many
    int stride = 1;       // the number of ranks
};
IterationShare iterationShare(long long first, long long end, int rank, int size);

}  // namespace bdpm
