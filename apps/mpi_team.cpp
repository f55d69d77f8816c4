// The MPI team (learn/team.hpp): the ranks of MPI_COMM_WORLD.
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <thread>

#include "team.hpp"

namespace critter {
namespace {

int checked(std::size_t bytes) {
  if (bytes > static_cast<std::size_t>(INT_MAX)) {
    throw std::runtime_error("a state of more than 2 GB cannot be sent in one MPI message");
  }
  return static_cast<int>(bytes);
}

// Waits for a collective to complete without spinning: a rank that waits (for rank 0's formation,
// say) sleeps instead of taking a core from the ranks that work. Polled every 0.1 to 5 ms.
void wait(MPI_Request& request) {
  auto pause = std::chrono::microseconds(100);
  for (int done = 0;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done != 0) return;
    std::this_thread::sleep_for(pause);
    pause = std::min<std::chrono::microseconds>(2 * pause, std::chrono::milliseconds(5));
  }
}

class MpiTeam final : public detail::Team {
 public:
  MpiTeam(int& argc, char**& argv) {
    MPI_Init(&argc, &argv);
    int rank = 0, size = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    rank_ = static_cast<std::size_t>(rank);
    size_ = static_cast<std::size_t>(size);
  }
  ~MpiTeam() override { MPI_Finalize(); }
  MpiTeam(const MpiTeam&) = delete;
  MpiTeam& operator=(const MpiTeam&) = delete;

  std::size_t rank() const override { return rank_; }
  std::size_t size() const override { return size_; }

  detail::Gathered gather(const detail::Bytes& mine) override {
    const int length = checked(mine.size());
    std::vector<int> lengths(rank_ == 0 ? size_ : 0);
    MPI_Request request;
    MPI_Igather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, 0, MPI_COMM_WORLD, &request);
    wait(request);
    std::vector<int> offsets(lengths.size());
    std::size_t total = 0;
    for (std::size_t r = 0; r < lengths.size(); ++r) {
      offsets[r] = checked(total);
      total += static_cast<std::size_t>(lengths[r]);
    }
    detail::Gathered out;
    out.bytes.resize(total);
    MPI_Gatherv(mine.data(), length, MPI_BYTE, out.bytes.data(), lengths.data(), offsets.data(),
                MPI_BYTE, 0, MPI_COMM_WORLD);
    const std::span<const std::byte> all(out.bytes);
    for (std::size_t r = 0; r < lengths.size(); ++r) {
      out.parts.push_back(
          all.subspan(static_cast<std::size_t>(offsets[r]), static_cast<std::size_t>(lengths[r])));
    }
    return out;
  }

  // Point to point: the length, then the bytes.
  void send(std::size_t to, const detail::Bytes& bytes) override {
    const int rank = static_cast<int>(to);
    std::uint64_t length = bytes.size();
    MPI_Request request;
    MPI_Isend(&length, 1, MPI_UINT64_T, rank, kTag, MPI_COMM_WORLD, &request);
    wait(request);
    MPI_Isend(bytes.data(), checked(bytes.size()), MPI_BYTE, rank, kTag, MPI_COMM_WORLD, &request);
    wait(request);
  }

  detail::Bytes receive(std::size_t from) override {
    const int rank = static_cast<int>(from);
    std::uint64_t length = 0;
    MPI_Request request;
    MPI_Irecv(&length, 1, MPI_UINT64_T, rank, kTag, MPI_COMM_WORLD, &request);
    wait(request);
    detail::Bytes bytes(length);
    MPI_Irecv(bytes.data(), checked(length), MPI_BYTE, rank, kTag, MPI_COMM_WORLD, &request);
    wait(request);
    return bytes;
  }

  void broadcast(detail::Bytes& bytes) override {
    std::uint64_t length = bytes.size();
    MPI_Request request;
    MPI_Ibcast(&length, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD, &request);
    wait(request);
    bytes.resize(length);
    MPI_Ibcast(bytes.data(), checked(length), MPI_BYTE, 0, MPI_COMM_WORLD, &request);
    wait(request);
  }

 private:
  static constexpr int kTag = 17;
  std::size_t rank_ = 0, size_ = 1;
};

}  // namespace

std::unique_ptr<detail::Team> join_team(int& argc, char**& argv) {
  // mpirun (Open MPI) tells its processes their rank; without it this is a process of its own,
  // which must not start MPI at all (a singleton MPI_Init is slow and may print warnings).
  if (std::getenv("OMPI_COMM_WORLD_SIZE") == nullptr && std::getenv("PMIX_RANK") == nullptr) {
    return nullptr;
  }
  return std::make_unique<MpiTeam>(argc, argv);
}

}  // namespace critter
