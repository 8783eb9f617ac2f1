// lidarpr._online: the online PlaceRecognizer, a module of its own because it links the
// place model (LibTorch): `import lidarpr` stays light, and this loads on first use of
// lidarpr.PlaceRecognizer.

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <exception>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "arrays.h"
#include "bank/describer_identity.h"
#include "bindings.h"
#include "config/experiment.h"
#include "core/error.h"
#include "core/memory.h"
#include "data/open_sequence.h"
#include "data/poses.h"
#include "data/sensor_model.h"
#include "recognition/place_recognizer.h"
#include "recognition/relocalizer.h"
#include "recognizer_factory/recognizer_factory.h"

namespace lidarpr::python {
namespace {

using recognition::Candidate;
using recognition::LoopDecision;
using recognition::PlaceRecognizer;
using recognition::VerificationResult;

std::vector<float> descriptor_of(const py::handle& object) {
  const py::array descriptor = as_array(object, "descriptor");
  require_array<float>(descriptor, 1, "descriptor");
  const auto* values = static_cast<const float*>(descriptor.data());
  return {values, values + descriptor.shape(0)};
}

py::dict times_of(const recognition::StageTimes& t) {
  py::dict d;
  d["preprocess_ms"] = t.preprocess_ms;
  d["project_ms"] = t.project_ms;
  d["describe_ms"] = t.describe_ms;
  d["search_ms"] = t.search_ms;
  d["verify_ms"] = t.verify_ms;
  d["queue_ms"] = t.queue_ms;
  d["total_ms"] = t.total_ms();
  return d;
}

void bind_results(py::module_& m) {
  py::class_<Candidate>(m, "Candidate", "A map entry that passed the policy's gates.")
      .def_readonly("id", &Candidate::id, "The entry's id in the map.")
      .def_readonly("frame_id", &Candidate::frame_id)
      .def_readonly("descriptor_distance", &Candidate::descriptor_distance,
                    "Squared L2 between the L2-normalised descriptors, in [0, 4]; Scan "
                    "Context's own distance (in [0, 2]) for describer scan_context.")
      .def_readonly("pose_distance_m", &Candidate::pose_distance_m,
                    "Distance between the pose estimates [m]; NaN when one is missing.")
      .def_readonly("gate_radius_m", &Candidate::gate_radius_m,
                    "The radius the entry had to lie within [m]; NaN with the gate off.")
      .def_readonly("travelled_since_m", &Candidate::travelled_since_m,
                    "Distance the pose estimates travelled from the entry to the query [m].")
      .def_readonly("yaw_deg", &Candidate::yaw_deg,
                    "The query's yaw in the entry's frame by the describer's own comparison "
                    "[deg] (Scan Context's shift), or None.")
      .def("__repr__", [](const Candidate& c) {
        return "<Candidate id " + std::to_string(c.id) + " distance " +
               std::to_string(c.descriptor_distance) + ">";
      });
  py::class_<VerificationResult>(m, "Verification", "The geometric check of a candidate.")
      .def_readonly("converged", &VerificationResult::converged)
      .def_readonly("overlap", &VerificationResult::overlap,
                    "Share of the aligned query's points with a candidate point within the "
                    "inlier distance.")
      .def_readonly("fitness", &VerificationResult::fitness,
                    "Mean squared distance of those inliers [m^2].")
      .def_readonly("accepted", &VerificationResult::accepted)
      .def_readonly("iterations", &VerificationResult::iterations,
                    "Registration iterations (fast_gicp; 0 for PCL's methods).")
      .def_property_readonly(
          "T_candidate_query",
          [](const VerificationResult& v) { return matrix_of(v.T_candidate_query); },
          "(4, 4) float64: p_candidate = T_candidate_query @ p_query.");
  py::class_<LoopDecision>(m, "LoopDecision", "What process() decided for one scan.")
      .def_readonly("id", &LoopDecision::id, "The id the scan got in the map.")
      .def_readonly("accepted", &LoopDecision::accepted, "A loop closure was accepted.")
      .def_readonly("candidate", &LoopDecision::candidate,
                    "The best candidate (also when rejected), or None.")
      .def_readonly("verification", &LoopDecision::verification,
                    "The geometric verification when the candidate was verified, or None.")
      .def_readonly("reason", &LoopDecision::reason, "Why it was not accepted; '' when it was.")
      .def_readonly("registrations", &LoopDecision::registrations,
                    "Registrations the verification ran (over candidates and initial guesses).")
      .def_readonly("pending", &LoopDecision::pending,
                    "The candidate waits for verification in the worker; take_verified() "
                    "gives the verified decision (same id) later.")
      .def_readonly("process_ms", &LoopDecision::process_ms, "Wall time of process() [ms].")
      .def_readonly("decided_ms", &LoopDecision::decided_ms,
                    "From the start of process() until the decision was final [ms].")
      .def_property_readonly(
          "times", [](const LoopDecision& d) { return times_of(d.times); },
          "Wall time of each stage [ms] and their total.")
      .def("__repr__", [](const LoopDecision& d) {
        return "<LoopDecision id " + std::to_string(d.id) +
               (d.pending    ? " pending: entry " + std::to_string(d.candidate->id)
                : d.accepted ? " accepted: entry " + std::to_string(d.candidate->id)
                             : " rejected: " + d.reason) +
               ">";
      });
}

void bind_recognizer(py::module_& m) {
  py::class_<PlaceRecognizer>(
      m, "PlaceRecognizer",
      "Online place recognition for a SLAM system: scans come in one by one with a pose "
      "estimate and a timestamp, are described, compared with the map under the loop "
      "policy, optionally verified, and added. Thread-safe as the C++ class: every method "
      "may be called from any thread, and each releases the GIL while it works.")
      .def(py::init([](const py::object& config,
                       const std::optional<std::filesystem::path>& checkpoint,
                       const std::optional<std::string>& sensor) {
             const auto held = config_or_defaults(config);  // keeps the config alive below
             const ExperimentConfig& c = held->get();
             const data::SensorModel model = sensor ? data::sensor_model_preset(*sensor)
                                                    : data::dataset_sensor_model(c.dataset);
             py::gil_scoped_release release;  // loading the backbone takes a while
             return recognizer_factory::make_recognizer(
                 c, checkpoint.value_or(std::filesystem::path()), model, /*need_threshold=*/false);
           }),
           py::arg("config") = py::none(), py::arg("checkpoint") = py::none(),
           py::arg("sensor") = py::none(),
           "The recognizer of a config: the place model of model.* over "
           "train.data.projection (checkpoint: a file or folder of `lidarpr train`; None: the "
           "untrained model, which needs a head without initialisation such as mean_std), "
           "loop.policy and loop.index. process() needs loop.policy.threshold (or set "
           "`threshold`). sensor: a beam-table preset; None: the dataset's own.")
      .def("__len__", &PlaceRecognizer::size, py::call_guard<py::gil_scoped_release>())
      .def_property_readonly(
          "describer",
          [](const PlaceRecognizer& r) { return from_json(bank::identity_to_json(r.describer())); },
          "What identifies its descriptors (a map of another describer is refused).")
      .def_property(
          "threshold",
          [](const PlaceRecognizer& r) -> py::object {
            std::optional<double> t;
            {
              py::gil_scoped_release release;  // waits for a process() in flight
              t = r.policy().threshold;
            }
            return t ? py::object(py::float_(*t)) : py::none();
          },
          [](PlaceRecognizer& r, std::optional<double> threshold) {
            py::gil_scoped_release release;
            auto policy = r.policy();
            policy.threshold = threshold;
            r.set_policy(policy);
          },
          "The acceptance threshold on the squared descriptor distance, in (0, 4]; None: unset.")
      .def(
          "describe",
          [](PlaceRecognizer& r, const py::array& points) {
            const data::Scan scan = scan_from_points(points);
            std::vector<float> descriptor;
            {
              py::gil_scoped_release release;
              descriptor = r.describe(scan);
            }
            const auto n = static_cast<py::ssize_t>(descriptor.size());
            return to_numpy(std::move(descriptor), {n});
          },
          py::arg("points"),
          "(D,) float32 L2-normalised descriptor of an (N, 4) float32 scan, equal to the row "
          "`lidarpr export` writes for it with the same checkpoint and settings.")
      .def(
          "add",
          [](PlaceRecognizer& r, const py::object& points, const py::object& pose, double timestamp,
             std::optional<std::int64_t> frame_id, const py::object& descriptor) {
            const auto T = pose_of(pose, "pose");
            if (descriptor.is_none()) {
              if (points.is_none()) fail("add: give the scan's points or its descriptor");
              const data::Scan scan = scan_from_points(as_array(points, "points"));
              py::gil_scoped_release release;
              return r.add(scan, T, timestamp, frame_id);
            }
            const auto values = descriptor_of(descriptor);
            std::optional<data::Scan> scan;
            if (!points.is_none()) scan = scan_from_points(as_array(points, "points"));
            py::gil_scoped_release release;
            return r.add(values, T, timestamp, frame_id, scan ? &*scan : nullptr);
          },
          py::arg("points") = py::none(), py::kw_only(), py::arg("pose") = py::none(),
          py::arg("timestamp"), py::arg("frame_id") = py::none(),
          py::arg("descriptor") = py::none(),
          "Adds a place: a scan (described here) or a descriptor made elsewhere (with its scan "
          "too when it should be verifiable). pose: (4, 4) float64 T_world_sensor or None; "
          "timestamp [s], not before the last entry's. A descriptor must be finite, not all "
          "zeros and of unit L2 norm within 1e-3, as describe() gives them. Returns its id.")
      .def(
          "query",
          [](const PlaceRecognizer& r, const py::array& descriptor, double timestamp,
             const py::object& pose) {
            recognition::QueryContext context{timestamp, pose_of(pose, "pose")};
            const auto values = descriptor_of(descriptor);
            py::gil_scoped_release release;
            return r.query(values, context);
          },
          py::arg("descriptor"), py::kw_only(), py::arg("timestamp"), py::arg("pose") = py::none(),
          "The policy's candidates for a descriptor taken at `timestamp` (and `pose`), nearest "
          "first, at most loop.policy.top_k. The descriptor is refused as add() refuses it "
          "(Scan Context's ring keys need only be finite and not all zeros).")
      .def(
          "process",
          [](PlaceRecognizer& r, const py::array& points, const py::object& pose, double timestamp,
             std::optional<std::int64_t> frame_id) {
            const data::Scan scan = scan_from_points(points);
            const auto T = pose_of(pose, "pose");
            py::gil_scoped_release release;
            return r.process(scan, T, timestamp, frame_id);
          },
          py::arg("points"), py::kw_only(), py::arg("pose") = py::none(), py::arg("timestamp"),
          py::arg("frame_id") = py::none(),
          "Describes the scan, queries the map, accepts the best candidate below the "
          "threshold (verified when the policy verifies) and adds the scan. Returns a "
          "LoopDecision: pending when its candidate is verified in the worker "
          "(loop.policy.verification.asynchronous), see take_verified().")
      .def("take_verified", &PlaceRecognizer::take_verified,
           py::call_guard<py::gil_scoped_release>(),
           "The verified decisions the worker delivered since the last call, in the order "
           "verified (a list of LoopDecision).")
      .def("wait_verified", &PlaceRecognizer::wait_verified,
           py::call_guard<py::gil_scoped_release>(),
           "Blocks until every verification queued so far has been delivered.")
      .def_property_readonly("pending_verifications", &PlaceRecognizer::pending_verifications,
                             "Verifications queued or running.")
      .def(
          "save",
          [](const PlaceRecognizer& r, const std::filesystem::path& folder) {
            py::gil_scoped_release release;
            r.save(folder);
          },
          py::arg("folder"),
          "Writes the map atomically: a descriptor bank (load_bank reads it) plus its extras. "
          "What a save killed mid-way left beside the folder is removed by the next save or "
          "load.")
      .def(
          "load",
          [](PlaceRecognizer& r, const std::filesystem::path& folder) {
            py::gil_scoped_release release;
            r.load(folder);
          },
          py::arg("folder"),
          "Replaces the map with a saved one, or a bank of `lidarpr export` made with the same "
          "model and settings.")
      .def(
          "set_poses",
          [](PlaceRecognizer& r, std::int64_t first, const py::object& poses) {
            const auto values = poses_of(poses, "poses");
            py::gil_scoped_release release;
            r.set_poses(first, values);
          },
          py::arg("first"), py::arg("poses"),
          "Replaces the pose estimates of entries first .. first + N - 1 with (N, 4, 4) float64 "
          "T_world_sensor (a session located in the map's frame, a trajectory a pose graph "
          "corrected); the radius gate uses them from the next query on.");
}

void bind_relocalizer(py::module_& m) {
  py::class_<recognition::Relocalizer>(
      m, "Relocalizer",
      "Relocalisation of a session in a prior map that shares no frame with it: the "
      "recognizer holds the map (load() it first); process() takes the session's own pose "
      "estimates, matches every scan against the whole map until a verified match locates "
      "the session (T_map_session), then hands the recognizer its estimates in the map's "
      "frame. Hand it the verified decisions the worker delivers (observe()).")
      .def(py::init([](PlaceRecognizer& recognizer, int confirmations, double agreement_m,
                       double agreement_deg) {
             recognition::RelocalizationConfig config;
             config.confirmations = confirmations;
             config.agreement_m = agreement_m;
             config.agreement_deg = agreement_deg;
             return std::make_unique<recognition::Relocalizer>(recognizer, config);
           }),
           py::arg("recognizer"), py::kw_only(), py::arg("confirmations") = 1,
           py::arg("agreement_m") = 2.0, py::arg("agreement_deg") = 3.0, py::keep_alive<1, 2>(),
           "confirmations: verified matches to the map that must agree (within agreement_m "
           "and agreement_deg) before the session's frame is adopted.")
      .def(
          "process",
          [](recognition::Relocalizer& r, const py::array& points, const py::object& pose,
             double timestamp, std::optional<std::int64_t> frame_id) {
            const data::Scan scan = scan_from_points(points);
            const auto T = pose_of(pose, "pose");
            if (!T) fail("pose: the session's (4, 4) pose estimate is required, got None");
            py::gil_scoped_release release;
            return r.process(scan, *T, timestamp, frame_id);
          },
          py::arg("points"), py::kw_only(), py::arg("pose"), py::arg("timestamp"),
          py::arg("frame_id") = py::none(),
          "The recognizer's process() with the session's own (4, 4) pose estimate.")
      .def("observe", &recognition::Relocalizer::observe, py::arg("decision"),
           py::call_guard<py::gil_scoped_release>(),
           "A verified decision delivered later (take_verified()); True when it located the "
           "session or re-anchored it.")
      .def_property_readonly("located", &recognition::Relocalizer::located)
      .def_property_readonly(
          "T_map_session",
          [](const recognition::Relocalizer& r) -> py::object {
            const auto T = r.T_map_session();
            return T ? py::object(matrix_of(*T)) : py::none();
          },
          "(4, 4) float64: the session's frame in the map's; None before location.")
      .def(
          "to_map",
          [](const recognition::Relocalizer& r, const py::object& pose) -> py::object {
            const auto T = pose_of(pose, "pose");
            if (!T) fail("pose: expected a (4, 4) float64 matrix, got None");
            const auto mapped = r.to_map(*T);
            return mapped ? py::object(matrix_of(*mapped)) : py::none();
          },
          py::arg("pose"), "A session pose in the map's frame; None before location.")
      .def(
          "set_T_map_session",
          [](recognition::Relocalizer& r, const py::object& T) {
            const auto value = pose_of(T, "T_map_session");
            if (!value) fail("T_map_session: expected a (4, 4) float64 matrix, got None");
            r.set_T_map_session(*value);
          },
          py::arg("T_map_session"),
          "The back end's estimate of the session's frame (e.g. a pose graph anchored to the "
          "map).")
      .def_property_readonly("located_by", &recognition::Relocalizer::located_by,
                             "Id of the scan whose match located the session; None before.")
      .def_property_readonly("prior_entries", &recognition::Relocalizer::prior_entries,
                             "Entries of the prior map; the session's start at this id.");
}

}  // namespace

}  // namespace lidarpr::python

PYBIND11_MODULE(_online, m) {
  using namespace lidarpr::python;
  m.doc() = "lidarpr's online PlaceRecognizer (LibTorch); use it as lidarpr.PlaceRecognizer.";
  lidarpr::retain_freed_memory();
  // This module's errors are the main module's lidarpr.Error (one type to catch); the
  // reference is kept for the life of the process.
  translate_errors_into(
      py::object(py::module_::import("lidarpr._lidarpr").attr("Error")).release().ptr());
  bind_results(m);
  bind_recognizer(m);
  bind_relocalizer(m);
}
