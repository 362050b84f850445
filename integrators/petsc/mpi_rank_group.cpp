#include "integrators/petsc/mpi_rank_group.hpp"

// (petscsys.h first: it keeps Open MPI's C++ bindings out, which nothing here links)
#include <petscsys.h>

#include <mpi.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "integrators/petsc/petsc_backend.hpp"

namespace fiberdem {
namespace {

void check_mpi(int code, const char* call) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw std::runtime_error(std::string("MPI ") + call + " failed: " + std::string(text, length));
}

class MpiRankGroup final : public RankGroup {
 public:
  MpiRankGroup() {
    initialise_petsc();
    check_mpi(MPI_Comm_rank(PETSC_COMM_WORLD, &rank_), "MPI_Comm_rank");
    check_mpi(MPI_Comm_size(PETSC_COMM_WORLD, &size_), "MPI_Comm_size");
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void max(std::span<double> x) const override {
    check_mpi(MPI_Allreduce(MPI_IN_PLACE, x.data(), static_cast<int>(x.size()), MPI_DOUBLE, MPI_MAX,
                            PETSC_COMM_WORLD),
              "MPI_Allreduce (max)");
  }
  void sum(std::span<double> x) const override {
    // Gathered, then added in rank order: MPI_Allreduce's order of addition is the library's.
    std::vector<double> all(x.size() * static_cast<std::size_t>(size_));
    check_mpi(MPI_Allgather(x.data(), static_cast<int>(x.size()), MPI_DOUBLE, all.data(),
                            static_cast<int>(x.size()), MPI_DOUBLE, PETSC_COMM_WORLD),
              "MPI_Allgather (sum)");
    for (std::size_t k = 0; k < x.size(); ++k) {
      double s = 0.0;
      for (int r = 0; r < size_; ++r) s += all[static_cast<std::size_t>(r) * x.size() + k];
      x[k] = s;
    }
  }
  void share(std::span<double> x, std::span<const std::size_t> starts) const override {
    if (starts.size() != static_cast<std::size_t>(size_) + 1 || starts.back() != x.size())
      throw std::invalid_argument("RankGroup::share: starts do not fit the ranks or the vector");
    counts_.resize(static_cast<std::size_t>(size_));
    offsets_.resize(static_cast<std::size_t>(size_));
    for (std::size_t r = 0; r < counts_.size(); ++r) {
      counts_[r] = static_cast<int>(starts[r + 1] - starts[r]);
      offsets_[r] = static_cast<int>(starts[r]);
    }
    check_mpi(MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, x.data(), counts_.data(),
                             offsets_.data(), MPI_DOUBLE, PETSC_COMM_WORLD),
              "MPI_Allgatherv");
  }

 private:
  int rank_ = 0, size_ = 1;
  mutable std::vector<int> counts_, offsets_;
};

}  // namespace

std::shared_ptr<const RankGroup> make_mpi_rank_group() {
  return std::make_shared<MpiRankGroup>();
}

}  // namespace fiberdem
