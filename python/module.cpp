// The Python module critter._critter: it only registers the parts, one binding file each.
#include <string_view>

#include "bindings.hpp"

PYBIND11_MODULE(_critter, m) {
  namespace py = pybind11;
  m.doc() =
      "critter: a robot that knows nothing about its senses and motors learns them from a "
      "sensorimotor history (Pierce 1991).";
  // Bad input raises ValueError with the command line's one-line message.
  py::register_exception_translator([](std::exception_ptr error) {
    try {
      if (error) std::rethrow_exception(error);
    } catch (const critter::InputError& e) {
      // A message may quote bytes of the input (a file name, a field) that are not UTF-8.
      const std::string_view text = e.what();
      PyObject* message = PyUnicode_DecodeUTF8(text.data(), static_cast<Py_ssize_t>(text.size()),
                                               "backslashreplace");
      PyErr_SetObject(PyExc_ValueError, message);
      Py_XDECREF(message);
    }
  });
  critter::python::bind_history(m);
  critter::python::bind_worlds(m);
  critter::python::bind_learn(m);
  critter::python::bind_diagnosis(m);
  critter::python::bind_import(m);
}
