// What the binding files share: keywords to options, arrays, progress.
#include <fmt/format.h>

#include <algorithm>
#include <map>

#include "bindings.hpp"

namespace critter::python {

py::array_t<double> array_of(const std::vector<double>& values, std::size_t rows,
                             std::size_t columns) {
  py::array_t<double> out(
      std::vector<py::ssize_t>{static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(columns)});
  std::copy(values.begin(), values.begin() + static_cast<long>(rows * columns), out.mutable_data());
  return out;
}

py::array_t<double> array_of(const std::vector<double>& values) {
  py::array_t<double> out(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

py::array_t<std::int64_t> index_array(const std::vector<std::size_t>& values) {
  py::array_t<std::int64_t> out(static_cast<py::ssize_t>(values.size()));
  std::transform(values.begin(), values.end(), out.mutable_data(),
                 [](std::size_t v) { return static_cast<std::int64_t>(v); });
  return out;
}

namespace {

// A keyword's value as the command line would give it.
std::string option_text(const OptionField& field, const py::handle& value) {
  if (value.is_none()) return "auto";
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::isinstance<py::int_>(value) || py::hasattr(value, "__index__")) {
    return py::str(py::int_(py::reinterpret_borrow<py::object>(value)));
  }
  if (py::isinstance<py::float_>(value) || py::hasattr(value, "__float__")) {
    return py::repr(py::float_(py::reinterpret_borrow<py::object>(value)));
  }
  // Indices (a list of beams): a sequence of integers, as "3,7,8".
  if (py::isinstance<py::sequence>(value)) {
    const auto items = value.cast<py::sequence>();
    const bool indices = std::all_of(items.begin(), items.end(), [](const py::handle& item) {
      return py::isinstance<py::int_>(item) && !py::isinstance<py::bool_>(item);
    });
    if (indices && py::len(items) > 0) {
      std::string text;
      for (const auto& item : items) {
        text += (text.empty() ? "" : ",") + std::string(py::str(item));
      }
      return text;
    }
  }
  // Names (a table's columns): a sequence of strings, as "x,y,yaw".
  if (py::isinstance<py::sequence>(value)) {
    const auto items = value.cast<py::sequence>();
    const bool names = std::all_of(items.begin(), items.end(), [](const py::handle& item) {
      return py::isinstance<py::str>(item);
    });
    if (names && py::len(items) > 0) {
      std::string text;
      for (const auto& item : items) text += (text.empty() ? "" : ",") + item.cast<std::string>();
      return text;
    }
  }
  // Rectangles: a sequence of (x0, y0, x1, y1).
  if (py::isinstance<py::sequence>(value)) {
    std::string text;
    for (const auto& item : value.cast<py::sequence>()) {
      std::string rect;
      for (const auto& v : item.cast<py::sequence>()) {
        rect += (rect.empty() ? "" : ",") +
                std::string(py::repr(py::float_(py::reinterpret_borrow<py::object>(v))));
      }
      text += (text.empty() ? "" : ";") + rect;
    }
    return text;
  }
  throw py::type_error(fmt::format("option {} cannot take a value of type {}", field.name,
                                   std::string(py::str(value.get_type().attr("__name__")))));
}

}  // namespace

void set_options(const std::vector<TextOption>& options, const py::kwargs& keywords,
                 const std::string& function) {
  std::map<std::string, const TextOption*, std::less<>> by_name;
  for (const TextOption& o : options) by_name.emplace(std::string(o.field.name), &o);
  for (const auto& [key, value] : keywords) {
    const std::string name = py::str(key);
    const auto found = by_name.find(name);
    if (found == by_name.end()) {
      throw py::type_error(
          fmt::format("{}() got an unexpected keyword argument '{}'", function, name));
    }
    found->second->parse(option_text(found->second->field, value));
  }
}

std::string keyword_doc(const std::vector<TextOption>& options) {
  std::string doc;
  std::string_view group = "\x01";
  for (const TextOption& o : options) {
    if (o.group != group) {
      group = o.group;
      if (!group.empty()) doc += fmt::format("\n  {}\n", group);
    }
    std::string value = o.defaults.front();
    if (value == "auto" && o.kind == "auto|number") value = "None";
    doc += fmt::format("    {}={} ({}): {}\n", o.field.name, value, o.kind, o.field.help);
  }
  return doc;
}

Progress python_progress(const py::object& callback) {
  PyObject* const function = callback.is_none() ? nullptr : callback.ptr();
  return [function](std::string_view stage, std::size_t done, std::size_t total) {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (function == nullptr) return;
    const py::handle callable(function);
    callable(std::string(stage), done, total);
  };
}

}  // namespace critter::python
