// The Python module critter._critter: it only registers the parts, one binding file each.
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
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  critter::python::bind_history(m);
  critter::python::bind_worlds(m);
  critter::python::bind_learn(m);
  critter::python::bind_diagnosis(m);
  critter::python::bind_import(m);
}
