#include "bank/describer_identity.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "bank/bank.h"
#include "core/error.h"

namespace lidarpr::bank {
namespace {

std::string shown(const std::string& value) {
  return value.empty() ? std::string("none recorded") : "'" + value + "'";
}

}  // namespace

std::vector<std::string> identity_differences(const DescriberIdentity& found,
                                              const DescriberIdentity& expected,
                                              const std::string& expected_label) {
  std::vector<std::string> out;
  const auto compare = [&](const char* what, const std::string& theirs, const std::string& ours) {
    if (theirs != ours) {
      out.push_back(
          fmt::format("{} {} ({}: {})", what, shown(theirs), expected_label, shown(ours)));
    }
  };
  compare("describer", found.name, expected.name);
  if (found.dimension != expected.dimension) {
    out.push_back(fmt::format("descriptor dimension {} ({}: {})", found.dimension, expected_label,
                              expected.dimension));
  }
  compare("backbone checksum", found.backbone_checksum, expected.backbone_checksum);
  compare("checkpoint checksum", found.checkpoint_checksum, expected.checkpoint_checksum);
  compare("projection", found.projection, expected.projection);
  compare("projection settings", found.projection_hash, expected.projection_hash);
  return out;
}

void require_same_identity(const DescriberIdentity& found, const DescriberIdentity& expected,
                           const std::string& found_label, const std::string& remedy) {
  const auto differences = identity_differences(found, expected);
  if (differences.empty()) return;
  fail("{} was made by another model: {}; {}", found_label, fmt::join(differences, "; "), remedy);
}

DescriberIdentity identity_of(const BankMeta& meta, std::size_t dimension) {
  DescriberIdentity identity;
  identity.name = meta.describer;
  identity.dimension = dimension;
  identity.backbone_checksum = meta.backbone_checksum;
  identity.checkpoint_checksum = meta.checkpoint_checksum;
  identity.projection = meta.projection;
  identity.projection_hash = meta.projection_hash;
  return identity;
}

nlohmann::json identity_to_json(const DescriberIdentity& identity) {
  return {{"name", identity.name},
          {"dimension", identity.dimension},
          {"backbone_checksum", identity.backbone_checksum},
          {"checkpoint_checksum", identity.checkpoint_checksum},
          {"projection", identity.projection},
          {"projection_hash", identity.projection_hash}};
}

DescriberIdentity identity_from_json(const nlohmann::json& json, const std::string& origin) {
  if (!json.is_object()) fail("{}: the describer is not a JSON object", origin);
  DescriberIdentity identity;
  const auto text = [&](const char* key, std::string& out) {
    const auto it = json.find(key);
    if (it == json.end()) return;
    if (!it->is_string()) fail("{}: describer.{} is not a string", origin, key);
    out = it->get<std::string>();
  };
  text("name", identity.name);
  text("backbone_checksum", identity.backbone_checksum);
  text("checkpoint_checksum", identity.checkpoint_checksum);
  text("projection", identity.projection);
  text("projection_hash", identity.projection_hash);
  if (const auto it = json.find("dimension"); it != json.end()) {
    if (!it->is_number_unsigned()) fail("{}: describer.dimension is not a count", origin);
    identity.dimension = it->get<std::size_t>();
  }
  return identity;
}

}  // namespace lidarpr::bank
