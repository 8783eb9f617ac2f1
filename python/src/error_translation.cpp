// The translation of C++ exceptions into lidarpr.Error, compiled into both modules.

#include <exception>
#include <new>
#include <stdexcept>
#include <string>

#include "bindings.h"
#include "core/error.h"

namespace lidarpr::python {

void translate_errors_into(PyObject* error_type) {
  static PyObject* error = error_type;  // the module's lidarpr.Error, alive with the process
  // This module's C++ exceptions (a local translator: other modules' are theirs) become
  // lidarpr.Error with their message: a Python caller never sees a C++ type, and an
  // internal error (a bug) says so in its text.
  py::register_local_exception_translator([](std::exception_ptr thrown) {
    try {
      if (thrown) std::rethrow_exception(thrown);
    } catch (const Error& e) {
      PyErr_SetString(error, e.what());
    } catch (const py::error_already_set&) {
      throw;
    } catch (const py::builtin_exception&) {
      throw;
    } catch (const std::logic_error& e) {  // InternalError and the library's other bugs
      PyErr_SetString(error,
                      (std::string("internal error in lidarpr (please report it): ") + e.what())
                          .c_str());
    } catch (const std::bad_alloc&) {
      PyErr_SetString(PyExc_MemoryError, "lidarpr: out of memory");
    } catch (const std::exception& e) {
      PyErr_SetString(error, e.what());
    }
  });
}

}  // namespace lidarpr::python
