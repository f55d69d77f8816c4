// The processes that learn one history together (internal): a distributed run under MPI, or one
// process alone. The learner is written once against Team; the command line provides the MPI
// team (apps/mpi_team.cpp), so the library itself does not depend on MPI.
//
// How the work is shared (docs/commands.md, "Many processes"): the history is cut into segments
// (learn/segments.hpp) and rank r of K takes the segments [n r / K, n (r + 1) / K) of the n that
// the files hold. Every pass accumulates each segment from zero into the nodes of the canonical
// segment tree over the rank's range; the ranks then merge their trees pairwise (rank r takes the
// nodes of r + 1, then of r + 2, r + 4, ... while r is a multiple of twice that step), and rank 0
// completes the tree: the same merges a single process does, so the same model bit for bit for
// every K. Rank 0 learns the structure
// from pass 1 and sends every rank what pass 2 needs (the formations, the box ranges); only rank
// 0's model is complete.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <span>
#include <vector>

#include "critter/learn.hpp"
#include "util/pack.hpp"

namespace critter::detail {

// Every rank's bytes, in rank order, as views into one buffer.
struct Gathered {
  Bytes bytes;
  std::vector<std::span<const std::byte>> parts;
};

class Team {
 public:
  virtual ~Team() = default;
  virtual std::size_t rank() const = 0;
  virtual std::size_t size() const = 0;
  // Every rank's bytes, in rank order, on rank 0; nothing on the others. Collective.
  virtual Gathered gather(const Bytes& mine) = 0;
  // Rank 0's bytes on every rank. Collective.
  virtual void broadcast(Bytes& bytes) = 0;
  // Point to point: bytes for rank `to`, which takes them with receive(from this rank). For the
  // merges of a reduction tree; a team of one has no other rank and throws std::logic_error.
  virtual void send(std::size_t to, const Bytes& bytes);
  virtual Bytes receive(std::size_t from);
};

// A team of one: this process.
Team& solo_team();

// Runs work on every rank of the team (collective). When it throws on some rank, every rank
// throws the error of the lowest such rank, with its message: InputError when that was one,
// std::runtime_error otherwise. The ranks own the history in order, so that is the error a single
// process would have met first.
void agree(Team& team, const std::function<void()>& work);

// Learns from history files (one history, as learn() does) with the ranks of team sharing the
// work. Every rank must call it with the same paths and options. Rank 0 returns the model, the
// same bit for bit as learn(paths) returns; the other ranks return theirs without action spaces.
Model learn_together(std::span<const std::filesystem::path> paths, const LearnOptions& options,
                     const Progress& progress, Team& team);

}  // namespace critter::detail
