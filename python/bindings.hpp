// The Python module's parts: one binding file per area, each with a bind_* function that
// module.cpp calls, and the helpers they share (option keywords, numpy arrays, progress).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl/filesystem.h>

#include <optional>
#include <string>
#include <vector>

#include "critter/critter.hpp"

namespace critter::python {

namespace py = pybind11;

void bind_history(py::module_& m);
void bind_worlds(py::module_& m);
void bind_learn(py::module_& m);
void bind_diagnosis(py::module_& m);
void bind_import(py::module_& m);

// A history as Python holds it: numpy arrays that are read without a copy, the names and the
// truth file's text.
struct PyHistory {
  HistoryHeader header;
  py::array_t<double> senses;   // (steps, senses), C order
  py::array_t<double> actions;  // (steps, actions), C order
  // (steps,) episode labels when header.episodes.
  std::optional<py::array_t<std::int64_t>> episodes;
  std::string truth;     // JSON text, empty when there is none
  std::string metadata;  // an import's metadata (JSON text), empty otherwise

  std::size_t steps() const { return static_cast<std::size_t>(senses.shape(0)); }
  // A view of the arrays (which must stay alive and unchanged while it is used).
  HistoryView view() const;
};

// Takes over a History's values without copying them.
PyHistory to_python(History&& history);
// A history from arrays: `senses` (steps x senses) and `actions` (steps x actions, or None),
// converted once to C-contiguous float64 when they are not, and `episodes` (steps integer
// labels, or None); names default to s_0.. and a_0.., and get their prefix when they lack it.
// ValueError for a bad shape.
PyHistory history_from_arrays(const py::object& senses, const py::object& actions,
                              const py::object& sense_names, const py::object& action_names,
                              const py::object& episodes = py::none());

// A numpy array (rows x columns) that copies `values`.
py::array_t<double> array_of(const std::vector<double>& values, std::size_t rows,
                             std::size_t columns);
py::array_t<double> array_of(const std::vector<double>& values);
py::array_t<std::int64_t> index_array(const std::vector<std::size_t>& values);

// Sets fields of option structs from keyword arguments: every keyword must name an option of
// one of `options` (TypeError naming it otherwise) and its value must be one the command line
// would take (ValueError with the command line's message otherwise).
void set_options(const std::vector<TextOption>& options, const py::kwargs& keywords,
                 const std::string& function);
// The keyword lines for a docstring: name=default, what it takes, and its help.
std::string keyword_doc(const std::vector<TextOption>& options);

// A progress callback for the library that takes the GIL, lets Ctrl-C interrupt (by raising
// KeyboardInterrupt through the library) and calls `callback(stage, done, total)` when it is not
// None. callback must outlive the returned function.
Progress python_progress(const py::object& callback);

}  // namespace critter::python
