// Turn or travel (§4.8): critter.diagnose and its results.
#include <fmt/format.h>
#include <pybind11/stl.h>

#include "bindings.hpp"

namespace critter::python {

void bind_diagnosis(py::module_& m) {
  py::class_<StartDiagnosis>(m, "StartDiagnosis", "One start state's run of a repeated action.")
      .def_readonly("returns", &StartDiagnosis::returns)
      .def_readonly("median_distance", &StartDiagnosis::median_distance)
      .def_readonly("periodic", &StartDiagnosis::periodic)
      .def_readonly("period", &StartDiagnosis::period);

  py::class_<ActionDiagnosis>(m, "ActionDiagnosis", "An action repeated from several starts.")
      .def_property_readonly("action", [](const ActionDiagnosis& d) { return array_of(d.action); })
      .def_property_readonly(
          "verdict", [](const ActionDiagnosis& d) { return std::string(to_string(d.verdict)); })
      .def_readonly("period", &ActionDiagnosis::period)
      .def_readonly("period_spread", &ActionDiagnosis::period_spread)
      .def_readonly("periodic_starts", &ActionDiagnosis::periodic_starts)
      .def_readonly("starts", &ActionDiagnosis::starts);

  py::class_<PrimitiveDiagnosis>(m, "PrimitiveDiagnosis", "A primitive of a model, diagnosed.")
      .def_readonly("sensorium", &PrimitiveDiagnosis::sensorium)
      .def_readonly("component", &PrimitiveDiagnosis::component)
      .def_readonly("sign", &PrimitiveDiagnosis::sign)
      .def_property_readonly("action",
                             [](const PrimitiveDiagnosis& p) { return array_of(p.result.action); })
      .def_property_readonly(
          "verdict",
          [](const PrimitiveDiagnosis& p) { return std::string(to_string(p.result.verdict)); },
          "turn, travel or neither")
      .def_property_readonly("period", [](const PrimitiveDiagnosis& p) { return p.result.period; })
      .def_property_readonly("period_spread",
                             [](const PrimitiveDiagnosis& p) { return p.result.period_spread; })
      .def_readonly("result", &PrimitiveDiagnosis::result)
      .def_readonly("elsewhere", &PrimitiveDiagnosis::elsewhere)
      .def("__repr__", [](const PrimitiveDiagnosis& p) {
        return fmt::format("<critter.PrimitiveDiagnosis of PC{}: {}, period {:.3f}>",
                           p.component + 1, to_string(p.result.verdict), p.result.period);
      });

  py::class_<Diagnosis>(m, "Diagnosis", "Every primitive of a model, repeated in a world.")
      .def_readonly("world", &Diagnosis::world)
      .def_readonly("primitives", &Diagnosis::primitives)
      .def_property_readonly("travel", [](const Diagnosis& d) { return array_of(d.travel); })
      .def(
          "to_json", [](const Diagnosis& d) { return diagnosis_json(d); },
          "The text of diagnosis.json.")
      .def(
          "save",
          [](const Diagnosis& d, const std::filesystem::path& path) { save_diagnosis(d, path); },
          py::arg("path"), "Writes diagnosis.json.");

  DiagnosisOptions diagnosis_defaults;
  WorldOptions world_defaults;
  auto keywords = text_options(diagnosis_defaults);
  for (auto& o : text_options(world_defaults)) keywords.push_back(std::move(o));
  m.def(
      "diagnose",
      [](const Model& model, const std::string& world, const py::kwargs& kwargs) {
        DiagnosisOptions options;
        WorldOptions world_options;
        auto settable = text_options(options);
        for (auto& o : text_options(world_options)) settable.push_back(std::move(o));
        set_options(settable, kwargs, "diagnose");
        const auto made = make_world(world, world_options);
        py::gil_scoped_release unlocked;
        return diagnose(*made, model, options);
      },
      py::arg("model"), py::arg("world") = "critter",
      ("diagnose(model, world='critter', **options) -> Diagnosis\n\n"
       "Repeats every primitive of the model in a built-in world (with the options of the world "
       "the history came from): turn, with its period, travel or neither. Keywords:\n" +
       keyword_doc(keywords))
          .c_str());
}

}  // namespace critter::python
