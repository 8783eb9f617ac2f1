// lidarpr.Error and lidarpr.Config.

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <spdlog/spdlog.h>

#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "bindings.h"
#include "core/error.h"

namespace lidarpr::python {

void bind_errors(py::module_& m) {
  static py::exception<Error> error(m, "Error", PyExc_ValueError);
  error.doc() =
      "Bad input to lidarpr (a file, a config key, an array): the message names it and says "
      "what was expected. A ValueError.";
  translate_errors_into(error.ptr());
}

void bind_config(py::module_& m) {
  m.def(
      "set_log_level",
      [](const std::string& level) {
        const auto parsed = spdlog::level::from_str(level);
        if (parsed == spdlog::level::off && level != "off") {
          fail("set_log_level: unknown level '{}' (expected trace, debug, info, warning, error, "
               "critical or off)", level);
        }
        spdlog::set_level(parsed);
      },
      py::arg("level"),
      "How much the C++ side logs to stderr: 'trace', 'debug', 'info' (the default), "
      "'warning', 'error', 'critical' or 'off'.");

  py::class_<Config, std::shared_ptr<Config>>(
      m, "Config",
      "An experiment config (YAML file with its bases, `--set`-style overrides, defaults), bound "
      "and checked as the CLI does. Make it with lidarpr.load_config.")
      .def_property_readonly(
          "origin", [](const Config& c) { return c.loaded.origin; },
          "The file it was loaded from, or 'defaults'.")
      .def(
          "render", [](const Config& c) { return config::render_experiment(c.get()); },
          "The fully resolved config as YAML: every key, defaults included (what `lidarpr "
          "config show` prints).")
      .def("__repr__",
           [](const Config& c) { return "<lidarpr.Config from " + c.loaded.origin + ">"; });

  m.def(
      "load_config",
      [](const std::optional<std::filesystem::path>& path, const py::object& overrides) {
        return std::make_shared<Config>(
            Config{config::load_experiment(path, overrides_of(overrides))});
      },
      py::arg("path") = py::none(), py::arg("overrides") = py::none(),
      "Loads a YAML experiment config (None: the defaults) and applies overrides, a list such "
      "as ['eval.regime=inter', 'dataset.root=/data/kitti'] or a dict such as {'eval': "
      "{'regime': 'inter'}}, exactly as `lidarpr --config PATH --set KEY=VALUE`. Raises "
      "lidarpr.Error listing every unknown key or bad value. Every function that takes a "
      "config also takes such a dict, or None for the defaults.");
}

}  // namespace lidarpr::python
