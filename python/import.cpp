// Real robot logs: critter.import_carmen, critter.import_dpslam and critter.import_table.
#include <fmt/format.h>
#include <pybind11/stl.h>

#include "bindings.hpp"

namespace critter::python {
namespace {

// Binds `name(log, **options) -> History` to read(log, options, &result), with the import's
// metadata on the history and the keywords of Options in the docstring.
template <class Options, class Read>
void bind_importer(py::module_& m, const char* name, Read read, const std::string& what) {
  Options defaults;
  m.def(
      name,
      [name, read](const std::filesystem::path& log, const py::kwargs& kwargs) {
        Options options;
        set_options(text_options(options), kwargs, name);
        ImportResult result;
        History history;
        {
          py::gil_scoped_release unlocked;
          history = read(log, options, &result);
        }
        PyHistory out = to_python(std::move(history));
        out.metadata = result.metadata;
        return out;
      },
      py::arg("log"),
      (fmt::format("{}(log, **options) -> History\n\n{} Keywords:\n", name, what) +
       keyword_doc(text_options(defaults)))
          .c_str());
}

}  // namespace

void bind_import(py::module_& m) {
  bind_importer<CarmenImportOptions>(
      m, "import_carmen", read_carmen,
      "Reads a CARMEN log (FLASER, RLASER, ROBOTLASER or RAWLASER scans, gzip or not) as `critter "
      "import carmen` does: the beams are the senses, the motion to the next scan the action.");
  bind_importer<TableImportOptions>(
      m, "import_table", read_table,
      "Reads a table (CSV, gzip or not) of a robot's readings with its pose per row as `critter "
      "import table` does: every column but the pose's, the time's and those left out is a sense, "
      "the motion to the next row the action. Column lists are lists of names or text, e.g. "
      "pose=\"x,y,yaw\".");
  bind_importer<DpslamImportOptions>(
      m, "import_dpslam", read_dpslam,
      "Reads a DP-SLAM log (Odometry and Laser lines) as `critter import dpslam` does.");
}

}  // namespace critter::python
