// The team of processes this command runs in: an MPI job when critter was built with MPI
// (CRITTER_MPI) and started by mpirun, else none.
#pragma once

#include <memory>

#include "learn/team.hpp"

namespace critter {

// Joins the MPI job that started this process, or returns null (no MPI in this build, or not
// started by mpirun). The team leaves the job when destroyed.
std::unique_ptr<detail::Team> join_team(int& argc, char**& argv);

}  // namespace critter
