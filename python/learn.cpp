// Learning: critter.learn, critter.Model and its parts, critter.load_model.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <vector>

#include "bindings.hpp"

namespace critter::python {
namespace {

// The history given to learn: a History, or arrays of senses (and actions).
PyHistory history_argument(const py::object& history, const py::object& actions) {
  if (py::isinstance<PyHistory>(history)) {
    if (!actions.is_none()) {
      throw py::type_error("learn() takes actions only with an array of senses, not a History");
    }
    return history.cast<PyHistory>();
  }
  return history_from_arrays(history, actions, py::none(), py::none());
}

// The history files given to learn: a path (str or os.PathLike), or a list or tuple of them.
std::optional<std::vector<std::filesystem::path>> path_arguments(const py::object& history) {
  const auto is_path = [](const py::handle& item) {
    return py::isinstance<py::str>(item) || py::hasattr(item, "__fspath__");
  };
  const auto path_of = [](const py::handle& item) {
    return py::module_::import("os").attr("fsdecode")(item).cast<std::filesystem::path>();
  };
  if (is_path(history)) return std::vector{path_of(history)};
  if (!py::isinstance<py::list>(history) && !py::isinstance<py::tuple>(history)) {
    return std::nullopt;
  }
  std::vector<std::filesystem::path> paths;
  for (const auto& item : history) {
    if (!is_path(item)) return std::nullopt;
    paths.push_back(path_of(item));
  }
  if (paths.empty()) throw py::value_error("learn() needs at least one history file");
  return paths;
}

py::dict options_dict(const LearnOptions& options) {
  py::dict out;
  for_each_leaf(options, [&](const OptionField& field, const auto& member) {
    using T = std::remove_cvref_t<decltype(member)>;
    if constexpr (std::is_same_v<T, std::optional<double>>) {
      out[py::str(std::string(field.name))] = member ? py::cast(*member) : py::none();
    } else if constexpr (std::is_enum_v<T>) {
      out[py::str(std::string(field.name))] = std::string(to_string(member));
    } else {
      out[py::str(std::string(field.name))] = member;
    }
  });
  return out;
}

py::array_t<double> positions(const std::vector<Point>& points) {
  std::vector<double> flat;
  for (const Point& p : points) flat.insert(flat.end(), p.begin(), p.end());
  return array_of(flat, points.size(), 2);
}

}  // namespace

void bind_learn(py::module_& m) {
  py::class_<PrincipalComponent>(m, "Component", "A principal field of the amvf table (§4.7).")
      .def_readonly("singular_value", &PrincipalComponent::singular_value)
      .def_readonly("variance_fraction", &PrincipalComponent::variance_fraction)
      .def_property_readonly(
          "field",
          [](const PrincipalComponent& c) { return array_of(c.field, c.field.size() / 2, 2); },
          "The unit-norm field: a 2-D vector per sensor of the sensorium, (k, 2).");

  py::class_<Primitive>(m, "Primitive",
                        "A primitive action: the box whose field best produces a component "
                        "(sign 1) or its opposite (sign -1).")
      .def_readonly("component", &Primitive::component)
      .def_property_readonly("action", [](const Primitive& p) { return array_of(p.action); })
      .def_readonly("sign", &Primitive::sign)
      .def_readonly("cosine", &Primitive::cosine)
      .def_readonly("share", &Primitive::share)
      .def_readonly("strength", &Primitive::strength)
      .def("__repr__", [](const Primitive& p) {
        return fmt::format("<critter.Primitive of PC{} ({}): {}, cosine {:.3f}>", p.component + 1,
                           p.sign > 0 ? "+" : "-", fmt::join(p.action, ", "), p.cosine);
      });

  py::class_<BoxField>(m, "Box", "An action box and its average motion vector field (§4.6).")
      .def_property_readonly("center", [](const BoxField& b) { return array_of(b.center); })
      .def_readonly("count", &BoxField::count)
      .def_readonly("used", &BoxField::used)
      .def_readonly("standard_error", &BoxField::standard_error)
      .def_property_readonly(
          "field", [](const BoxField& b) { return array_of(b.field, b.field.size() / 2, 2); })
      .def_property_readonly("coefficients",
                             [](const BoxField& b) { return array_of(b.coefficients); });

  py::class_<ActionSpace>(m, "ActionSpace", "What the actions do to a sensorium (§4.6-4.7).")
      .def_readonly("components", &ActionSpace::components)
      .def_readonly("primitives", &ActionSpace::primitives)
      .def_readonly("boxes", &ActionSpace::amvf)
      .def_readonly("dof", &ActionSpace::dof)
      .def_readonly("significant", &ActionSpace::significant)
      .def_readonly("noise_singular_value", &ActionSpace::noise_singular_value)
      .def_readonly("boxes_per_component", &ActionSpace::boxes_per_component)
      .def_property_readonly(
          "box_range", [](const ActionSpace& a) { return array_of(a.box_ranges); },
          "What the boxes of each action component span, [-r, r]: r per component.");

  py::class_<SenseScaling>(m, "SenseScaling",
                           "How a sense's raw values were scaled before pass 1 and pass 2 (a "
                           "record of model.json's normalization).")
      .def_property_readonly("kind",
                             [](const SenseScaling& s) { return std::string(to_string(s.kind)); })
      .def_readonly("low", &SenseScaling::low, "The raw value mapped to -1.")
      .def_readonly("high", &SenseScaling::high, "The raw value mapped to +1.")
      .def_readonly("sentinel", &SenseScaling::sentinel,
                    "The reading the sense repeats at an end of its range, or None.")
      .def_readonly("sentinel_edge", &SenseScaling::sentinel_edge)
      .def_readonly("sentinel_share", &SenseScaling::sentinel_share)
      .def("is_sentinel", &SenseScaling::is_sentinel, py::arg("value"))
      .def("__repr__", [](const SenseScaling& s) {
        return fmt::format("<critter.SenseScaling {} [{:.6g}, {:.6g}]{}>", to_string(s.kind), s.low,
                           s.high, s.sentinel ? fmt::format(", sentinel {:.6g}", *s.sentinel) : "");
      });

  py::class_<Sensorium>(m, "Sensorium", "A group of at least min_group senses with its layout.")
      .def_property_readonly("sensors",
                             [](const Sensorium& s) { return index_array(s.formation.sensors); })
      .def_property_readonly(
          "positions", [](const Sensorium& s) { return positions(s.formation.positions); },
          "The formation (§4.4): (k, 2), in the order of sensors, largest distance 1.")
      .def_property_readonly("initial_positions",
                             [](const Sensorium& s) { return positions(s.formation.initial); })
      .def_property_readonly("stress", [](const Sensorium& s) { return s.formation.stress; })
      .def_property_readonly(
          "neighbours_chosen_by", [](const Sensorium& s) { return s.formation.graph; },
          "Which distances chose the formation graph's neighbours: d1 or scaled.")
      .def_property_readonly(
          "kept_nearest", [](const Sensorium& s) { return s.formation.kept_nearest; },
          "Sensors whose two nearest in the layout are their two nearest by the distances.")
      .def_property_readonly(
          "action_space",
          [](const Sensorium& s) -> const std::optional<ActionSpace>& { return s.action_space; },
          py::return_value_policy::reference_internal)
      .def_readonly("action_note", &Sensorium::action_note)
      .def_readonly("isolated_units", &Sensorium::isolated_units)
      .def_readonly("motion_levels", &Sensorium::motion_levels,
                    "Levels of its motion detectors: 1, the paper's alone; more when a step "
                    "moves the pattern by more than a spacing.");

  py::class_<Model>(m, "Model", "What critter learned from a history: the contract of model.json.")
      .def_property_readonly("sense_names", [](const Model& model) { return model.header.senses; })
      .def_property_readonly("action_names",
                             [](const Model& model) { return model.header.actions; })
      .def_readonly("steps", &Model::steps)
      .def_readonly("groups", &Model::groups)
      .def_readonly("mcrt", &Model::mcrt)
      .def_readonly("threshold", &Model::threshold)
      .def_readonly("threshold_reason", &Model::threshold_reason)
      .def_readonly("sensoria", &Model::sensoria, py::return_value_policy::reference_internal)
      .def_readonly("dead", &Model::dead, "Senses that never changed: in no group.")
      .def_readonly("normalization", &Model::normalization,
                    "How every sense was scaled: one SenseScaling per sense.")
      .def_readonly("box_ranges", &Model::box_ranges,
                    "What the action boxes of each component span, [-r, r] (empty: [-1, 1]).")
      .def_readonly("boxes_per_component", &Model::boxes_per_component,
                    "The action boxes per component of pass 2: as given, or chosen (11, 9 or 7) "
                    "when boxes_per_component=0, the default.")
      .def_property_readonly(
          "distance",
          [](const Model& model) {
            const std::size_t n = model.distances.n;
            py::dict out;
            out["d1"] = array_of(model.distances.d1, n, n);
            out["d2"] = array_of(model.distances.d2, n, n);
            out["d3"] = array_of(model.distances.d3, n, n);
            out["d"] = array_of(model.distances.d, n, n);
            return out;
          },
          "The metrics d1, d2, d3 and d (§4.2), each (senses x senses).")
      .def_property_readonly(
          "parameters", [](const Model& model) { return options_dict(model.options); },
          "Every option the model was learned with, by keyword.")
      .def_property_readonly("timings", [](const Model& model) { return model.timings.stages; })
      .def_property_readonly(
          "timing_parts", [](const Model& model) { return model.timings.parts; },
          "(stage, part, seconds) of each timed part of a stage, such as pass 1's "
          "'waiting for the history'.")
      .def_property_readonly(
          "timing_amounts", [](const Model& model) { return model.timings.amounts; },
          "(stage, what, how much) of the work that has a ceiling on the machine: pass 1's "
          "'pair-steps' and 'steps of statistics', pass 2's 'steps', and what each pass read: "
          "'steps from the history files' or 'bytes from the spill'.")
      .def(
          "save",
          [](const Model& model, const std::filesystem::path& outdir, const py::object& history,
             const py::object& diagnosis) {
            ReportInputs report;
            report.history = "memory";
            if (!history.is_none()) {
              const auto& h = history.cast<const PyHistory&>();
              if (!h.truth.empty()) report.truth = parse_truth(h.truth, "the history's truth");
            }
            if (!diagnosis.is_none()) report.diagnosis = diagnosis.cast<Diagnosis>();
            py::gil_scoped_release unlocked;
            save_model(model, outdir, report);
          },
          py::arg("outdir"), py::kw_only(), py::arg("history") = py::none(),
          py::arg("diagnosis") = py::none(),
          "Writes outdir/model.json, the figures and report.html (all or none). With the "
          "History it was learned from (a simulated one has a truth) and a Diagnosis, the report "
          "measures them.")
      .def(
          "to_json", [](const Model& model) { return model_json(model); },
          "The text of model.json.")
      .def("__eq__", [](const Model& a, const Model& b) { return a == b; })
      .def("__repr__", [](const Model& model) {
        return fmt::format("<critter.Model: {} steps, {} senses, {} groups, {} sensoria>",
                           model.steps, model.header.sense_count(), model.groups.size(),
                           model.sensoria.size());
      });

  LearnOptions defaults;
  m.def(
      "learn",
      [](const py::object& history, const py::object& actions, const py::object& progress,
         const py::kwargs& kwargs) {
        LearnOptions options;
        set_options(text_options(options), kwargs, "learn");
        if (const auto paths = path_arguments(history)) {
          if (!actions.is_none()) throw py::type_error("learn() takes actions only with arrays");
          const Progress report = python_progress(progress);
          py::gil_scoped_release unlocked;
          return learn(std::span<const std::filesystem::path>(*paths), options, report);
        }
        const PyHistory h = history_argument(history, actions);
        const HistoryView view = h.view();
        const Progress report = python_progress(progress);
        py::gil_scoped_release unlocked;
        return learn(view, options, report);
      },
      py::arg("history"), py::arg("actions") = py::none(), py::kw_only(),
      py::arg("progress") = py::none(),
      ("learn(history, actions=None, *, progress=None, **options) -> Model\n\n"
       "Learns a History, or arrays: senses (steps x senses) and actions (steps x actions, in "
       "[-1, 1]), or history files streamed as critter learn does: a path, or a list of paths "
       "learned as one history with each file an episode of its own. C-contiguous float64 "
       "arrays are read without a copy; the GIL is released, so threads can learn at once; "
       "Ctrl-C interrupts. progress(stage, done, total), if given, is called after every chunk. "
       "Bad input raises ValueError, an unknown keyword TypeError. Keywords (the command "
       "line's flags, with its defaults):\n" +
       keyword_doc(text_options(defaults)))
          .c_str());

  m.def(
      "load_model",
      [](const std::filesystem::path& path) {
        py::gil_scoped_release unlocked;
        return load_model(path);
      },
      py::arg("path"), "Reads a model.json written by critter learn or Model.save.");
}

}  // namespace critter::python
