// What critter's MPI module (libcritter_mpi.so, apps/mpi_module.cpp) gives the command line. The
// command line loads it only when mpirun started it, so that a command run alone loads none of
// MPI's libraries (some 6 400 relocations and 3 ms at every start).
#pragma once

#include <cstddef>
#include <vector>

namespace critter::mpi {

using Bytes = std::vector<std::byte>;

// MPI over MPI_COMM_WORLD, as learn/team.hpp's Team needs it. Errors are thrown as
// std::runtime_error.
struct Calls {
  // MPI_Init, and this process's rank and the job's size.
  void (*init)(int* argc, char*** argv, std::size_t* rank, std::size_t* size);
  void (*finalize)();
  // Every rank's bytes in rank order into `all` on rank 0, with each rank's length in `lengths`
  // (both left empty on the other ranks).
  void (*gather)(const Bytes& mine, Bytes& all, std::vector<std::size_t>& lengths);
  void (*send)(std::size_t to, const Bytes& bytes);
  void (*receive)(std::size_t from, Bytes& bytes);
  // Rank 0's bytes on every rank.
  void (*broadcast)(Bytes& bytes);
};

// The module's file name, and its one symbol: a function returning its calls.
inline constexpr const char* kModuleFile = "libcritter_mpi.so";
inline constexpr const char* kCallsSymbol = "critter_mpi_calls";
using CallsFunction = const Calls* (*)();

}  // namespace critter::mpi
