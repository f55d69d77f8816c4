// Histories: critter.History, read_history, write_history.
#include <fmt/format.h>
#include <pybind11/stl.h>

#include "bindings.hpp"

namespace critter::python {
namespace {

// A numpy array that owns a vector's values, without copying them.
py::array_t<double> own(std::vector<double>&& values, std::size_t rows, std::size_t columns) {
  auto* kept = new std::vector<double>(std::move(values));
  py::capsule free(kept, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>(
      std::vector<py::ssize_t>{static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(columns)},
      kept->data(), free);
}

// A 2-D C-contiguous float64 array of `what`, converted once when it is not one.
py::array_t<double> matrix(const py::object& value, const char* what) {
  auto array = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!array) {
    throw py::value_error(fmt::format("{} must be an array of numbers", what));
  }
  if (array.ndim() != 2) {
    throw py::value_error(fmt::format("{} must be a 2-D array (steps x {}), got {} dimensions",
                                      what, what, array.ndim()));
  }
  return array;
}

std::vector<std::string> names(const py::object& given, const char* prefix, std::size_t count,
                               const char* what) {
  std::vector<std::string> out;
  if (given.is_none()) {
    for (std::size_t k = 0; k < count; ++k) out.push_back(fmt::format("{}{}", prefix, k));
    return out;
  }
  for (const auto& name : given.cast<py::sequence>()) {
    std::string text = py::str(name);
    if (!text.starts_with(prefix)) text = prefix + text;
    out.push_back(std::move(text));
  }
  if (out.size() != count) {
    throw py::value_error(
        fmt::format("{} names {} columns, but the array has {}", what, out.size(), count));
  }
  return out;
}

py::object json_or_none(const std::string& text) {
  if (text.empty()) return py::none();
  return py::module_::import("json").attr("loads")(text);
}

HistoryFormat format_for(const std::string& format, const std::filesystem::path& path) {
  if (format == "csv") return HistoryFormat::csv;
  if (format == "npy") return HistoryFormat::npy;
  if (format != "auto") {
    throw py::value_error(fmt::format("format '{}' is not one of: auto, csv, npy", format));
  }
  return path.extension() == ".csv" ? HistoryFormat::csv : HistoryFormat::npy;
}

}  // namespace

HistoryView PyHistory::view() const {
  const std::size_t t = steps();
  std::span<const std::int64_t> labels;
  if (episodes) labels = std::span(episodes->data(), t);
  return HistoryView(header, t, std::span(senses.data(), t * header.sense_count()),
                     std::span(actions.data(), t * header.action_count()), labels);
}

PyHistory to_python(History&& history) {
  PyHistory out;
  out.header = std::move(history.header);
  const std::size_t t = history.steps;
  out.senses = own(std::move(history.senses), t, out.header.sense_count());
  out.actions = own(std::move(history.actions), t, out.header.action_count());
  if (out.header.episodes) {
    auto* kept = new std::vector<std::int64_t>(std::move(history.episodes));
    py::capsule free(kept, [](void* p) { delete static_cast<std::vector<std::int64_t>*>(p); });
    out.episodes = py::array_t<std::int64_t>(
        std::vector<py::ssize_t>{static_cast<py::ssize_t>(kept->size())}, kept->data(), free);
  }
  out.truth = std::move(history.truth);
  return out;
}

PyHistory history_from_arrays(const py::object& senses, const py::object& actions,
                              const py::object& sense_names, const py::object& action_names,
                              const py::object& episodes) {
  PyHistory out;
  out.senses = matrix(senses, "senses");
  const auto steps = static_cast<std::size_t>(out.senses.shape(0));
  if (actions.is_none()) {
    out.actions = py::array_t<double>(std::vector<py::ssize_t>{static_cast<py::ssize_t>(steps), 0});
  } else {
    out.actions = matrix(actions, "actions");
  }
  if (static_cast<std::size_t>(out.actions.shape(0)) != steps) {
    throw py::value_error(
        fmt::format("senses have {} steps but actions have {}; each row is a "
                    "step, the same in both",
                    steps, out.actions.shape(0)));
  }
  out.header.senses =
      names(sense_names, "s_", static_cast<std::size_t>(out.senses.shape(1)), "sense_names");
  out.header.actions =
      names(action_names, "a_", static_cast<std::size_t>(out.actions.shape(1)), "action_names");
  check_header(out.header, "history");
  if (!episodes.is_none()) {
    auto labels =
        py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(episodes);
    if (!labels || labels.ndim() != 1 || static_cast<std::size_t>(labels.shape(0)) != steps) {
      throw py::value_error(
          fmt::format("episodes must be {} integer labels, one per step (a 1-D array)", steps));
    }
    out.episodes = std::move(labels);
    out.header.episodes = true;
  }
  return out;
}

void bind_history(py::module_& m) {
  py::class_<PyHistory>(m, "History",
                        "A sensorimotor history: senses (steps x senses) and the action taken "
                        "after each (steps x actions), numpy float64.")
      .def(py::init(&history_from_arrays), py::arg("senses"), py::arg("actions") = py::none(),
           py::arg("sense_names") = py::none(), py::arg("action_names") = py::none(),
           py::arg("episodes") = py::none(),
           "A history from arrays: senses (steps x senses), actions (steps x actions in [-1, "
           "1], or None), episodes (one integer label per step, or None: one episode; no "
           "statistic pairs two steps whose labels differ). C-contiguous float64 arrays are kept "
           "without a copy. Names default to s_0.. and a_0..; a name without its prefix gets it.")
      .def_readonly("senses", &PyHistory::senses)
      .def_readonly("actions", &PyHistory::actions)
      .def_property_readonly("sense_names", [](const PyHistory& h) { return h.header.senses; })
      .def_property_readonly("action_names", [](const PyHistory& h) { return h.header.actions; })
      .def_property_readonly("steps", &PyHistory::steps)
      .def_property_readonly(
          "episodes",
          [](const PyHistory& h) -> py::object {
            if (!h.episodes) return py::none();
            return *h.episodes;
          },
          "The episode label of every step (numpy int64), None for a history of one episode.")
      .def_property_readonly(
          "truth", [](const PyHistory& h) { return json_or_none(h.truth); },
          "The simulator's truth file as a dict, None for a history without one.")
      .def_property_readonly(
          "metadata", [](const PyHistory& h) { return json_or_none(h.metadata); },
          "An imported log's metadata (action scales, timestamps) as a dict, else None.")
      .def("__len__", &PyHistory::steps)
      .def("__repr__", [](const PyHistory& h) {
        return fmt::format("<critter.History: {} steps, {} senses, {} actions>", h.steps(),
                           h.header.sense_count(), h.header.action_count());
      });

  m.def(
      "read_history",
      [](const std::filesystem::path& path) {
        History history;
        {
          py::gil_scoped_release unlocked;
          history = read_history(path);
        }
        return to_python(std::move(history));
      },
      py::arg("path"),
      "Reads a history: a CSV file or an NPY folder, with its truth file when one lies beside "
      "it.");
  m.def(
      "write_history",
      [](const PyHistory& history, const std::filesystem::path& path, const std::string& format) {
        const HistoryView view = history.view();
        const HistoryFormat chosen = format_for(format, path);
        py::gil_scoped_release unlocked;
        write_history(path, view, chosen, history.truth);
      },
      py::arg("history"), py::arg("path"), py::arg("format") = "auto",
      "Writes a history (and its truth file, when it has one): format csv, npy, or auto (csv "
      "when the path ends in .csv, else an NPY folder).");
}

}  // namespace critter::python
