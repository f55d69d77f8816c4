// Real robot logs: critter.import_carmen and critter.import_dpslam.
#include <pybind11/stl.h>

#include "bindings.hpp"

namespace critter::python {

void bind_import(py::module_& m) {
  CarmenImportOptions defaults;
  m.def(
      "import_carmen",
      [](const std::filesystem::path& log, const py::kwargs& kwargs) {
        CarmenImportOptions options;
        set_options(text_options(options), kwargs, "import_carmen");
        ImportResult result;
        History history;
        {
          py::gil_scoped_release unlocked;
          history = read_carmen(log, options, &result);
        }
        PyHistory out = to_python(std::move(history));
        out.metadata = result.metadata;
        return out;
      },
      py::arg("log"),
      ("import_carmen(log, **options) -> History\n\n"
       "Reads a CARMEN log (FLASER, RLASER, ROBOTLASER or RAWLASER scans, gzip or not) as "
       "`critter import carmen` "
       "does: the beams are the senses, the motion to the next scan the action. Keywords:\n" +
       keyword_doc(text_options(defaults)))
          .c_str());
  DpslamImportOptions dpslam_defaults;
  m.def(
      "import_dpslam",
      [](const std::filesystem::path& log, const py::kwargs& kwargs) {
        DpslamImportOptions options;
        set_options(text_options(options), kwargs, "import_dpslam");
        ImportResult result;
        History history;
        {
          py::gil_scoped_release unlocked;
          history = read_dpslam(log, options, &result);
        }
        PyHistory out = to_python(std::move(history));
        out.metadata = result.metadata;
        return out;
      },
      py::arg("log"),
      ("import_dpslam(log, **options) -> History\n\n"
       "Reads a DP-SLAM log (Odometry and Laser lines) as `critter import dpslam` does. "
       "Keywords:\n" +
       keyword_doc(text_options(dpslam_defaults)))
          .c_str());
}

}  // namespace critter::python
