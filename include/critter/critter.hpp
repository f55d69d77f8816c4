// critter: learning an uninterpreted sensorimotor apparatus, after Pierce (1991), "Learning turn
// and travel actions with an uninterpreted sensorimotor apparatus". This umbrella header only
// includes the parts, in the order of the pipeline.
#pragma once

#include "critter/critter_world.hpp"  // §3 the critter world
#include "critter/error.hpp"          // InputError
#include "critter/history.hpp"        // §4.1 histories: CSV and NPY files, streaming readers
#include "critter/simulate.hpp"       // random wander -> history + truth
#include "critter/svg.hpp"            // figures
#include "critter/world.hpp"          // the World interface
