#pragma once
/// \file
/// One name table per enum, written next to the enum; its names, its parser, the config
/// schema's allowed values and the error messages all read it, so a value added to the
/// enum is added in one place:
///
///   inline const EnumNames<Regime>& regime_names() {
///     static const EnumNames<Regime> names{{Regime::kIntra, "intra"}, {Regime::kInter, "inter"}};
///     return names;
///   }
///   regime_names().name(Regime::kInter) == "inter";
///   regime_names().parse("intra", "regime") == Regime::kIntra;  // else lidarpr::Error
///   f.add_enum("regime", &C::regime, regime_names().pairs(), "...");  // the schema

#include <fmt/format.h>

#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/error.h"

namespace lidarpr {

template <typename E>
class EnumNames {
 public:
  /// The values with their names, in the order users see them listed.
  EnumNames(std::initializer_list<std::pair<E, const char*>> entries) {
    for (const auto& [value, name] : entries) entries_.emplace_back(value, name);
  }

  /// The name of `value`; every value of the enum has one (an InternalError otherwise).
  const std::string& name(E value) const {
    for (const auto& [item, text] : entries_) {
      if (item == value) return text;
    }
    throw InternalError(fmt::format("enum value {} has no name", static_cast<long long>(value)));
  }

  /// The value called `text`, or nullopt.
  std::optional<E> find(std::string_view text) const {
    for (const auto& [item, name] : entries_) {
      if (name == text) return item;
    }
    return std::nullopt;
  }

  /// The value called `text`; throws lidarpr::Error "unknown <what> '<text>' (expected
  /// one of: a, b, c)".
  E parse(std::string_view text, std::string_view what) const {
    if (const auto found = find(text)) return *found;
    fail("unknown {} '{}' (expected one of: {})", what, text, joined());
  }

  /// Every name, in table order.
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& entry : entries_) out.push_back(entry.second);
    return out;
  }

  /// The names separated by `separator`, the last two by `last` ("a, b or c").
  std::string joined(std::string_view separator = ", ", std::string_view last = ", ") const {
    std::string out;
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      if (i > 0) out += i + 1 == entries_.size() ? last : separator;
      out += entries_[i].second;
    }
    return out;
  }

  /// (name, value) pairs, as the config schema's add_enum takes them.
  std::vector<std::pair<std::string, E>> pairs() const {
    std::vector<std::pair<std::string, E>> out;
    for (const auto& [item, name] : entries_) out.emplace_back(name, item);
    return out;
  }

 private:
  std::vector<std::pair<E, std::string>> entries_;
};

}  // namespace lidarpr
