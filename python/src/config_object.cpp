#include <optional>
#include <string>
#include <vector>

#include <pybind11/stl.h>

#include "bindings.h"
#include "core/error.h"

namespace lidarpr::python {
namespace {

/// A value of a config dict in the YAML flow syntax `--set` takes: strings as they are,
/// booleans as true/false, everything else as JSON (numbers, lists, maps: JSON is YAML).
std::string flow_text(const py::handle& given, const std::string& key) {
  py::object value = py::reinterpret_borrow<py::object>(given);
  if (py::hasattr(value, "__fspath__")) value = py::module_::import("os").attr("fspath")(value);
  // numpy scalars (np.float32(0.5), np.int64(3), np.bool_) as the Python values they hold
  if (py::hasattr(value, "item") && py::hasattr(value, "dtype")) value = value.attr("item")();
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? "true" : "false";
  if (value.is_none()) return "null";
  try {
    return py::module_::import("json").attr("dumps")(value).cast<std::string>();
  } catch (const py::error_already_set&) {
    fail("config dict: the value of '{}' ({}) is not a number, string, bool, list or dict", key,
         std::string(py::str(py::type::of(value).attr("__name__"))));
  }
}

void flatten(const py::dict& dict, const std::string& prefix, std::vector<std::string>& out) {
  for (const auto& [key, value] : dict) {
    if (!py::isinstance<py::str>(key)) {
      fail("config dict: keys are strings such as 'dataset.root', got {}",
           std::string(py::repr(key)));
    }
    const std::string path = prefix.empty() ? key.cast<std::string>()
                                            : prefix + "." + key.cast<std::string>();
    if (py::isinstance<py::dict>(value)) {
      flatten(value.cast<py::dict>(), path, out);
    } else {
      out.push_back(path + "=" + flow_text(value, path));
    }
  }
}

}  // namespace

std::vector<std::string> overrides_of(const py::object& overrides) {
  if (overrides.is_none()) return {};
  if (py::isinstance<py::dict>(overrides)) {
    std::vector<std::string> out;
    flatten(overrides.cast<py::dict>(), "", out);
    return out;
  }
  if (py::isinstance<py::str>(overrides)) return {overrides.cast<std::string>()};
  try {
    return overrides.cast<std::vector<std::string>>();
  } catch (const py::cast_error&) {
    fail("overrides: expected a list of 'key=value' strings or a dict of keys, got {}",
         std::string(py::str(py::type::of(overrides).attr("__name__"))));
  }
}

std::shared_ptr<Config> config_or_defaults(const py::object& config) {
  if (config.is_none()) {
    return std::make_shared<Config>(Config{config::load_experiment(std::nullopt, {})});
  }
  if (py::isinstance<py::dict>(config)) {
    return std::make_shared<Config>(
        Config{config::load_experiment(std::nullopt, overrides_of(config))});
  }
  try {
    return config.cast<std::shared_ptr<Config>>();
  } catch (const py::cast_error&) {
    fail("config: expected a lidarpr.Config (lidarpr.load_config), a dict of keys such as "
         "{{'dataset.root': '/data/kitti'}}, or None for the defaults; got {}",
         std::string(py::str(py::type::of(config).attr("__name__"))));
  }
}

}  // namespace lidarpr::python
