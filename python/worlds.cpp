// The simulated worlds: critter.simulate and critter.world_names.
#include <pybind11/stl.h>

#include "bindings.hpp"

namespace critter::python {

void bind_worlds(py::module_& m) {
  m.def("world_names", &world_names, "The built-in worlds: critter, tank, eye, laser.");

  SimulateOptions simulate_defaults;
  WorldOptions world_defaults;
  auto keywords = text_options(simulate_defaults);
  for (auto& o : text_options(world_defaults)) keywords.push_back(std::move(o));
  m.def(
      "simulate",
      [](const std::string& world, const py::object& progress, const py::kwargs& kwargs) {
        SimulateOptions options;
        WorldOptions world_options;
        auto settable = text_options(options);
        for (auto& o : text_options(world_options)) settable.push_back(std::move(o));
        set_options(settable, kwargs, "simulate");
        const auto made = make_world(world, world_options);
        const Progress report = python_progress(progress);
        History history;
        {
          py::gil_scoped_release unlocked;
          history = simulate(*made, options, [&](std::size_t done, std::size_t total) {
            report("simulate", done, total);
          });
        }
        return to_python(std::move(history));
      },
      py::arg("world") = "critter", py::kw_only(), py::arg("progress") = py::none(),
      ("simulate(world='critter', *, progress=None, **options) -> History\n\n"
       "Runs a built-in world (critter, tank, eye, laser) and returns its history with the "
       "truth. progress(stage, done, total), if given, is called every 4096 steps. Keywords "
       "(the command line's flags):\n" +
       keyword_doc(keywords))
          .c_str());
}

}  // namespace critter::python
