#pragma once
/// \file
/// What made a set of descriptors: the one identity that banks, online maps, calibrated
/// thresholds and the describers that use them carry, and compare wherever two of them
/// meet (a map loaded into a recognizer, a threshold read for it, a bank used as a map).
/// Two describers with the same identity give interchangeable descriptors.
///
/// A checkpoint records the input half of it (the projection kind and settings hash it was
/// trained on, model::ModelInput), and its own checksum stands for the trained weights.

#include <cstddef>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace lidarpr::bank {

struct BankMeta;

struct DescriberIdentity {
  std::string name;                 ///< e.g. "dinov3-netvlad-bev"
  std::size_t dimension = 0;        ///< D
  std::string backbone_checksum;    ///< hex64 of the backbone file; empty when training-free
  std::string checkpoint_checksum;  ///< hex64 of the checkpoint file; empty when untrained
  std::string projection;           ///< Projection kind ("bev", "range", ...); empty: own input
  /// projection::settings_hash of the tensors described: preprocessing, the projection
  /// kind and its settings (a training-free describer's own settings hash).
  std::string projection_hash;
};

/// What differs between `found` (a map's, a threshold's) and `expected` (the recognizer's
/// own, or the one `expected_label` names), one readable line per field; empty when they are the
/// same. A field that `found` does not record is a difference too, named as such.
std::vector<std::string> identity_differences(
    const DescriberIdentity& found, const DescriberIdentity& expected,
    const std::string& expected_label = "this recognizer");

/// Throws lidarpr::Error "`found_label` was made by another model: <differences>" unless
/// the two are the same; `remedy` ends the message (e.g. "calibrate again").
void require_same_identity(const DescriberIdentity& found, const DescriberIdentity& expected,
                           const std::string& found_label, const std::string& remedy);

/// The identity a bank's meta records for its `dimension`-wide descriptors.
DescriberIdentity identity_of(const BankMeta& meta, std::size_t dimension);

/// As an object of the six fields (thresholds and loop metrics store it so).
nlohmann::json identity_to_json(const DescriberIdentity& identity);
/// Reads identity_to_json's object; throws lidarpr::Error naming `origin` for a field of
/// the wrong type. Fields it lacks stay empty (and so differ from a describer's).
DescriberIdentity identity_from_json(const nlohmann::json& json, const std::string& origin);

}  // namespace lidarpr::bank
