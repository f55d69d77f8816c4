// critter: learning an uninterpreted sensorimotor apparatus, after Pierce (1991), "Learning turn
// and travel actions with an uninterpreted sensorimotor apparatus". This umbrella header only
// includes the parts, in the order of the pipeline.
#pragma once

#include "critter/error.hpp"    // InputError
#include "critter/options.hpp"  // the field tables of every options struct

#include "critter/history.hpp"  // §4.1 histories: in memory, CSV and NPY files, streaming readers
#include "critter/import.hpp"   // real robot logs -> histories

#include "critter/critter_world.hpp"  // §3 the critter world (and the tank)
#include "critter/eye_world.hpp"      // §6 the roving eye
#include "critter/laser_world.hpp"    // a laser fan in physical units
#include "critter/simulate.hpp"       // random wander -> history + truth
#include "critter/world.hpp"          // the World interface
#include "critter/worlds.hpp"         // the built-in worlds by name

#include "critter/formation.hpp"         // §4.4 formation
#include "critter/grouping.hpp"          // §4.3 mcrt, closure, threshold sweep
#include "critter/metric.hpp"            // §4.2 d1, d2, d3, d
#include "critter/sense_statistics.hpp"  // §4.1-4.2 pass 1

#include "critter/action_space.hpp"  // §4.7 principal fields and primitives
#include "critter/amvf.hpp"          // §4.6 average motion vector fields
#include "critter/diagnosis.hpp"     // §4.8 turn or travel
#include "critter/motion.hpp"        // §4.5 local motion detectors

#include "critter/learn.hpp"     // the whole learner, and the Model it finds
#include "critter/model_io.hpp"  // save_model, load_model
#include "critter/report.hpp"    // the truth, the quality measures, the HTML report
