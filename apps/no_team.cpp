// A build without MPI: every command is a process of its own.
#include "team.hpp"

namespace critter {

std::unique_ptr<detail::Team> join_team(int&, char**&) {
  return nullptr;
}

}  // namespace critter
