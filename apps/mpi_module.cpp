// critter's MPI module (apps/mpi_module.hpp): the ranks of MPI_COMM_WORLD, for the command line
// to load under mpirun.
#include "mpi_module.hpp"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdint>
#include <stdexcept>
#include <thread>

namespace critter::mpi {
namespace {

constexpr int kTag = 17;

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

int rank_of_this() {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  return rank;
}

void init(int* argc, char*** argv, std::size_t* rank, std::size_t* size) {
  MPI_Init(argc, argv);
  int r = 0, s = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  *rank = static_cast<std::size_t>(r);
  *size = static_cast<std::size_t>(s);
}

void finalize() {
  MPI_Finalize();
}

void gather(const Bytes& mine, Bytes& all, std::vector<std::size_t>& lengths) {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const bool root = rank_of_this() == 0;
  const int length = checked(mine.size());
  std::vector<int> counts(root ? static_cast<std::size_t>(size) : 0);
  MPI_Request request;
  MPI_Igather(&length, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD, &request);
  wait(request);
  std::vector<int> offsets(counts.size());
  std::size_t total = 0;
  lengths.clear();
  for (std::size_t r = 0; r < counts.size(); ++r) {
    offsets[r] = checked(total);
    total += static_cast<std::size_t>(counts[r]);
    lengths.push_back(static_cast<std::size_t>(counts[r]));
  }
  all.resize(total);
  MPI_Gatherv(mine.data(), length, MPI_BYTE, all.data(), counts.data(), offsets.data(), MPI_BYTE, 0,
              MPI_COMM_WORLD);
}

// Point to point: the length, then the bytes.
void send(std::size_t to, const Bytes& bytes) {
  const int rank = static_cast<int>(to);
  std::uint64_t length = bytes.size();
  MPI_Request request;
  MPI_Isend(&length, 1, MPI_UINT64_T, rank, kTag, MPI_COMM_WORLD, &request);
  wait(request);
  MPI_Isend(bytes.data(), checked(bytes.size()), MPI_BYTE, rank, kTag, MPI_COMM_WORLD, &request);
  wait(request);
}

void receive(std::size_t from, Bytes& bytes) {
  const int rank = static_cast<int>(from);
  std::uint64_t length = 0;
  MPI_Request request;
  MPI_Irecv(&length, 1, MPI_UINT64_T, rank, kTag, MPI_COMM_WORLD, &request);
  wait(request);
  bytes.resize(length);
  MPI_Irecv(bytes.data(), checked(length), MPI_BYTE, rank, kTag, MPI_COMM_WORLD, &request);
  wait(request);
}

void broadcast(Bytes& bytes) {
  std::uint64_t length = bytes.size();
  MPI_Request request;
  MPI_Ibcast(&length, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD, &request);
  wait(request);
  bytes.resize(length);
  MPI_Ibcast(bytes.data(), checked(length), MPI_BYTE, 0, MPI_COMM_WORLD, &request);
  wait(request);
}

constexpr Calls kCalls = {init, finalize, gather, send, receive, broadcast};

}  // namespace
}  // namespace critter::mpi

extern "C" __attribute__((visibility("default"))) const critter::mpi::Calls* critter_mpi_calls() {
  return &critter::mpi::kCalls;
}
