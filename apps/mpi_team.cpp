// The MPI team (learn/team.hpp): the ranks of MPI_COMM_WORLD, through critter's MPI module
// (apps/mpi_module.hpp), which is loaded only when mpirun started this process.
#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "mpi_module.hpp"
#include "team.hpp"

namespace critter {
namespace {

class MpiTeam final : public detail::Team {
 public:
  MpiTeam(const mpi::Calls& calls, int& argc, char**& argv) : calls_(calls) {
    calls_.init(&argc, &argv, &rank_, &size_);
  }
  ~MpiTeam() override { calls_.finalize(); }
  MpiTeam(const MpiTeam&) = delete;
  MpiTeam& operator=(const MpiTeam&) = delete;

  std::size_t rank() const override { return rank_; }
  std::size_t size() const override { return size_; }

  detail::Gathered gather(const detail::Bytes& mine) override {
    detail::Gathered out;
    std::vector<std::size_t> lengths;
    calls_.gather(mine, out.bytes, lengths);
    const std::span<const std::byte> all(out.bytes);
    std::size_t offset = 0;
    for (const std::size_t length : lengths) {
      out.parts.push_back(all.subspan(offset, length));
      offset += length;
    }
    return out;
  }
  void send(std::size_t to, const detail::Bytes& bytes) override { calls_.send(to, bytes); }
  detail::Bytes receive(std::size_t from) override {
    detail::Bytes bytes;
    calls_.receive(from, bytes);
    return bytes;
  }
  void broadcast(detail::Bytes& bytes) override { calls_.broadcast(bytes); }

 private:
  const mpi::Calls& calls_;
  std::size_t rank_ = 0, size_ = 1;
};

// The module: beside this executable (the build folder), else where it is installed
// (CRITTER_MPI_MODULE_DIR, relative to the executable's folder).
const mpi::Calls& load_module() {
  std::error_code error;
  const auto folder = std::filesystem::read_symlink("/proc/self/exe", error).parent_path();
  std::vector<std::filesystem::path> places = {folder / mpi::kModuleFile,
                                               folder / CRITTER_MPI_MODULE_DIR / mpi::kModuleFile};
  std::string why;
  for (const auto& place : places) {
    if (!std::filesystem::exists(place, error)) continue;
    // Kept loaded to the end of the process, as MPI's libraries must be.
    void* module = ::dlopen(place.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (module == nullptr) {
      why = ::dlerror();
      continue;
    }
    const auto calls = reinterpret_cast<mpi::CallsFunction>(::dlsym(module, mpi::kCallsSymbol));
    if (calls != nullptr) return *calls();
    why = place.string() + " has no " + mpi::kCallsSymbol;
  }
  throw std::runtime_error("started by mpirun, but critter's MPI module (" +
                           std::string(mpi::kModuleFile) + ") could not be loaded from " +
                           places.front().parent_path().string() + " or " +
                           places.back().parent_path().lexically_normal().string() +
                           (why.empty() ? std::string(": it is in neither") : ": " + why));
}

}  // namespace

std::unique_ptr<detail::Team> join_team(int& argc, char**& argv) {
  // mpirun (Open MPI) tells its processes their rank; without it this is a process of its own,
  // which must not start MPI at all (a singleton MPI_Init is slow and may print warnings).
  if (std::getenv("OMPI_COMM_WORLD_SIZE") == nullptr && std::getenv("PMIX_RANK") == nullptr) {
    return nullptr;
  }
  return std::make_unique<MpiTeam>(load_module(), argc, argv);
}

}  // namespace critter
