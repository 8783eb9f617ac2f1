#include "recognition/place_recognizer.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <shared_mutex>

#include "bank/descriptors.h"
#include "core/elapsed.h"
#include "core/error.h"
#include "core/serial_worker.h"
#include "core/voxel_key.h"

namespace lidarpr::recognition {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool finite_pose(const Eigen::Isometry3d& pose) {
  return pose.matrix().allFinite();
}

const DescriberIdentity& identity_of(const std::unique_ptr<ScanDescriber>& describer) {
  if (describer == nullptr) fail("a PlaceRecognizer needs a describer (got none)");
  return describer->identity();
}

}  // namespace

void check_policy(const LoopPolicy& p) {
  const auto require = [](bool ok, const std::string& key, double value,
                          const std::string& expected) {
    if (!ok) fail("loop.policy.{}: got {}, expected {}", key, value, expected);
  };
  require(std::isfinite(p.exclude_recent_s) && p.exclude_recent_s >= 0, "exclude_recent_s",
          p.exclude_recent_s, ">= 0");
  require(p.exclude_recent_entries >= 0, "exclude_recent_entries", p.exclude_recent_entries,
          ">= 0");
  require(std::isfinite(p.window_s) && p.window_s >= 0, "window_s", p.window_s, ">= 0");
  require(std::isfinite(p.radius_m) && p.radius_m >= 0, "radius_m", p.radius_m, ">= 0");
  require(std::isfinite(p.drift_per_m) && p.drift_per_m >= 0, "drift_per_m", p.drift_per_m, ">= 0");
  require(p.top_k >= 1, "top_k", p.top_k, ">= 1");
  if (p.threshold) {
    require(
        std::isfinite(*p.threshold) && *p.threshold > 0 && *p.threshold <= kMaxAcceptanceThreshold,
        "threshold", *p.threshold, "a squared distance of L2-normalised descriptors, in (0, 4]");
  }
  const auto& v = p.verification;
  if (v.method != VerificationMethod::kNone) {
    require(v.voxel_size_m == 0 || v.voxel_size_m >= kMinVoxelSizeM, "verification.voxel_size_m",
            v.voxel_size_m,
            fmt::format("0 (every point) or >= {} m: the voxel grid reaches {} voxels each way of "
                        "the sensor, too few for a scan at a smaller size",
                        kMinVoxelSizeM, kVoxelKeyReach));
    require(v.max_correspondence_m > 0, "verification.max_correspondence_m", v.max_correspondence_m,
            "> 0");
    require(v.max_iterations >= 1, "verification.max_iterations", v.max_iterations, ">= 1");
    require(v.normal_neighbours >= 3, "verification.normal_neighbours", v.normal_neighbours,
            ">= 3");
    require(v.queue_capacity >= 1, "verification.queue_capacity", v.queue_capacity, ">= 1");
    require(v.max_candidates >= 1, "verification.max_candidates", v.max_candidates, ">= 1");
    require(v.max_registrations >= 1, "verification.max_registrations", v.max_registrations,
            ">= 1");
    require(v.max_registrations_from_yaw >= 0, "verification.max_registrations_from_yaw",
            v.max_registrations_from_yaw, ">= 0 (0: max_registrations)");
    require(v.max_fitness > 0, "verification.max_fitness", v.max_fitness, "> 0");
    require(v.inlier_distance_m > 0, "verification.inlier_distance_m", v.inlier_distance_m, "> 0");
    require(v.min_overlap >= 0 && v.min_overlap <= 1, "verification.min_overlap", v.min_overlap,
            "in [0, 1]");
    for (std::size_t i = 0; i < v.coarse_voxels_m.size(); ++i) {
      const double size = v.coarse_voxels_m[i];
      require(size >= kMinVoxelSizeM && (i == 0 || size < v.coarse_voxels_m[i - 1]),
              fmt::format("verification.coarse_voxels_m[{}]", i), size,
              fmt::format(">= {} m and below the size before it (coarsest first)", kMinVoxelSizeM));
    }
  }
}

/// The recognizer's state and workings (the header's PlaceRecognizer forwards to it): the
/// map and its lock, the describer and its lock, the verification worker and the delivered
/// decisions.
class PlaceRecognizer::Impl {
 public:
  Impl(std::unique_ptr<ScanDescriber> describer, LoopPolicy policy, MapIndexConfig index);

  const DescriberIdentity& describer() const;
  LoopPolicy policy() const;
  void set_policy(const LoopPolicy& policy);
  std::size_t size() const;
  MapEntry entry(std::int64_t id) const;

  std::vector<float> describe(const data::Scan& scan, StageTimes* times = nullptr);

  std::int64_t add(const data::Scan& scan, const std::optional<Eigen::Isometry3d>& T_world_sensor,
                   double timestamp_s, std::optional<std::int64_t> frame_id = std::nullopt);
  std::int64_t add(const std::vector<float>& descriptor,
                   const std::optional<Eigen::Isometry3d>& T_world_sensor, double timestamp_s,
                   std::optional<std::int64_t> frame_id = std::nullopt,
                   const data::Scan* scan = nullptr);

  std::vector<Candidate> query(const std::vector<float>& descriptor,
                               const QueryContext& context) const;
  std::vector<Candidate> query(const std::vector<float>& descriptor, const QueryContext& context,
                               const LoopPolicy& policy) const;

  LoopDecision process(const data::Scan& scan,
                       const std::optional<Eigen::Isometry3d>& T_world_sensor, double timestamp_s,
                       std::optional<std::int64_t> frame_id = std::nullopt);

  std::vector<LoopDecision> take_verified();
  void set_on_verified(std::function<void(const LoopDecision&)> callback);
  void wait_verified();
  std::size_t pending_verifications() const;

  void save(const std::filesystem::path& dir,
            const std::function<void(const std::filesystem::path&)>& extra = {}) const;
  void set_poses(std::int64_t first, const std::vector<Eigen::Isometry3d>& poses);

  void load(const std::filesystem::path& dir);

 private:
  /// One candidate to verify and the initial relative poses to register from, in turn.
  struct VerificationAttempt {
    Candidate candidate;
    std::vector<Eigen::Isometry3d> initial_T_candidate_query;
  };
  /// A verification handed to the worker (or run at once when synchronous).
  struct VerificationJob {
    LoopDecision decision;                      ///< process()'s, pending
    std::vector<VerificationAttempt> attempts;  ///< Nearest candidate first
    VerificationConfig config;
    std::chrono::steady_clock::time_point process_start, submitted;
    std::uint64_t map_generation = 0;  ///< The map the ids belong to (load() makes a new one)
  };

  /// add() once the descriptor is known and checked; caller holds the write lock.
  std::int64_t add_locked(const std::vector<float>& descriptor,
                          const std::optional<Eigen::Isometry3d>& T_world_sensor,
                          double timestamp_s, std::optional<std::int64_t> frame_id,
                          std::optional<VerificationCloud> cloud, const std::vector<float>* row);
  /// The scan's verification cloud when `policy` verifies.
  static std::optional<VerificationCloud> cloud_for(const data::Scan* scan,
                                                    const LoopPolicy& policy);
  /// process()'s first step: the policy it runs under, after checking the threshold and the
  /// scan's pose and stamp (under the shared lock).
  LoopPolicy policy_for(const std::optional<Eigen::Isometry3d>& T_world_sensor,
                        double timestamp_s) const;
  /// process() under the write lock: the candidates, the accept rule's ruling into
  /// `decision`, the scan added; the verification job when the ruling is to verify (its
  /// process_start and decision unset).
  std::optional<VerificationJob> decide_and_add(
      const std::vector<float>& descriptor, const std::vector<float>& row,
      const std::optional<Eigen::Isometry3d>& T_world_sensor, double timestamp_s,
      std::optional<std::int64_t> frame_id, std::optional<VerificationCloud> cloud,
      const LoopPolicy& policy, LoopDecision& decision);
  /// Runs `job` at once (synchronous verification) or hands it to the worker: the decision
  /// pending, or rejected when the worker's queue is full.
  LoopDecision hand_off(VerificationJob job, LoopDecision decision, const LoopPolicy& policy);
  /// The decision of `job` once verified (never throws: a failure is a rejection).
  LoopDecision run_verification(const VerificationJob& job);
  /// Entry `id`'s cloud with what `config` registers with (computed once, then kept), from
  /// map `generation`; throws when load() has replaced that map since.
  std::shared_ptr<const VerificationCloud> prepared_cloud(std::int64_t id,
                                                          const VerificationConfig& config,
                                                          std::uint64_t generation);
  void deliver(LoopDecision decision);
  std::vector<Candidate> query_locked(const std::vector<float>& descriptor,
                                      const QueryContext& context, const LoopPolicy& policy,
                                      double* search_ms, const std::vector<float>* query_row) const;
  /// describe() and the scan's re-ranking row (empty for a describer without).
  std::vector<float> describe(const data::Scan& scan, StageTimes* times, std::vector<float>& row);
  void check_entry(const std::optional<Eigen::Isometry3d>& T_world_sensor,
                   double timestamp_s) const;
  /// Throws naming `what` unless a descriptor given from outside (of the describer's
  /// dimension: another is named under the lock) has finite values, is not all zeros and,
  /// unless the describer re-ranks (keys searched as they are), has unit L2 norm within
  /// bank::kUnitNormTolerance.
  void check_descriptor(const std::vector<float>& descriptor, const char* what) const;
  /// The candidates of `candidates` below the threshold that have a cloud, with their initial
  /// guesses (loop_config.h, VerificationConfig), within the policy's budget; caller holds
  /// the lock.
  std::vector<VerificationAttempt> verification_attempts(
      const std::vector<Candidate>& candidates,
      const std::optional<Eigen::Isometry3d>& T_world_sensor, const LoopPolicy& policy) const;

  std::unique_ptr<ScanDescriber> describer_;
  /// The describer's re-ranking (fixed for its life), read once: its kind, parameters, width.
  bank::RerankData reranking_;
  std::size_t rerank_candidates_ = 0;  ///< Its `candidates` parameter (0 without re-ranking)
  LoopPolicy policy_;
  MapIndexConfig index_config_;
  PlaceMap map_;
  mutable std::shared_mutex map_mutex_;
  std::mutex describe_mutex_;
  std::uint64_t map_generation_ = 0;  ///< Counts load()s; guarded by map_mutex_
  std::mutex delivered_mutex_;
  std::condition_variable callback_done_;
  std::vector<LoopDecision> delivered_;
  std::function<void(const LoopDecision&)> on_verified_;
  int callbacks_running_ = 0;  ///< Guarded by delivered_mutex_
  /// One worker for the recognizer's life (the queue's bound is given per submission).
  /// Last: stopped, its queue run and delivered, before the members above go.
  SerialWorker worker_;
};

PlaceRecognizer::Impl::Impl(std::unique_ptr<ScanDescriber> describer, LoopPolicy policy,
                            MapIndexConfig index)
    : describer_(std::move(describer)),
      reranking_(describer_->reranking()),
      rerank_candidates_(
          reranking_.empty() ? 0 : static_cast<std::size_t>(reranking_.parameter("candidates"))),
      policy_(std::move(policy)),
      index_config_(index),
      map_(identity_of(describer_), index, reranking_) {
  check_policy(policy_);
}

// worker_, the last member, is destroyed first: the queued verifications are run and
// delivered while everything they use still exists.
const DescriberIdentity& PlaceRecognizer::Impl::describer() const {
  return describer_->identity();
}

LoopPolicy PlaceRecognizer::Impl::policy() const {
  std::shared_lock lock(map_mutex_);
  return policy_;
}

void PlaceRecognizer::Impl::set_policy(const LoopPolicy& policy) {
  check_policy(policy);
  std::unique_lock lock(map_mutex_);
  policy_ = policy;
}

std::size_t PlaceRecognizer::Impl::size() const {
  std::shared_lock lock(map_mutex_);
  return map_.size();
}

MapEntry PlaceRecognizer::Impl::entry(std::int64_t id) const {
  std::shared_lock lock(map_mutex_);
  return map_.entry(id);
}

std::vector<float> PlaceRecognizer::Impl::describe(const data::Scan& scan, StageTimes* times) {
  std::vector<float> row;
  return describe(scan, times, row);
}

std::vector<float> PlaceRecognizer::Impl::describe(const data::Scan& scan, StageTimes* times,
                                                   std::vector<float>& row) {
  std::lock_guard lock(describe_mutex_);
  auto descriptor = describer_->describe_with_row(scan, times, row);
  if (descriptor.size() != describer().dimension) {
    fail("the describer '{}' gave {} values, expected {}", describer().name, descriptor.size(),
         describer().dimension);
  }
  if (row.size() != reranking_.width) {
    fail("the describer '{}' gave a re-ranking row of {} values, expected {}", describer().name,
         row.size(), reranking_.width);
  }
  return descriptor;
}

void PlaceRecognizer::Impl::check_entry(const std::optional<Eigen::Isometry3d>& T_world_sensor,
                                        double timestamp_s) const {
  if (!std::isfinite(timestamp_s))
    fail("timestamp {} is not a finite number of seconds", timestamp_s);
  if (T_world_sensor && !finite_pose(*T_world_sensor)) {
    fail("the pose estimate holds a non-finite value (NaN or infinity)");
  }
  if (map_.size() > 0) {
    const double last = map_.entry(static_cast<std::int64_t>(map_.size()) - 1).timestamp_s;
    if (timestamp_s < last) {
      fail("timestamp {:.6f} s goes back in time: the last entry was stamped {:.6f} s", timestamp_s,
           last);
    }
  }
}

std::int64_t PlaceRecognizer::Impl::add(const data::Scan& scan,
                                        const std::optional<Eigen::Isometry3d>& T_world_sensor,
                                        double timestamp_s, std::optional<std::int64_t> frame_id) {
  {
    std::shared_lock lock(map_mutex_);
    check_entry(T_world_sensor, timestamp_s);  // before the (slow) description
  }
  std::vector<float> row;
  const auto descriptor = describe(scan, nullptr, row);
  auto cloud = cloud_for(&scan, policy());
  std::unique_lock lock(map_mutex_);
  return add_locked(descriptor, T_world_sensor, timestamp_s, frame_id, std::move(cloud), &row);
}

void PlaceRecognizer::Impl::check_descriptor(const std::vector<float>& descriptor,
                                             const char* what) const {
  if (descriptor.size() != describer().dimension) return;  // named by the map's own check
  for (std::size_t j = 0; j < descriptor.size(); ++j) {
    if (!std::isfinite(descriptor[j])) {
      fail("{} holds {} at {}: a descriptor must be finite", what, descriptor[j], j);
    }
  }
  const double norm = bank::l2_norm(descriptor.data(), descriptor.size());
  if (norm == 0) fail("{} is all zeros: no describer of a place gives one", what);
  // A re-ranking describer's keys are searched as they are (Scan Context's ring keys); every
  // other describer's descriptors are L2-normalised, their distances within [0, 4].
  if (reranking_.empty() && !(std::abs(norm - 1.0) <= bank::kUnitNormTolerance)) {
    fail(
        "{} has L2 norm {:.6g}, but {} descriptors are L2-normalised (norm 1 within {}), their "
        "squared distances in [0, 4]: normalise it",
        what, norm, describer().name, bank::kUnitNormTolerance);
  }
}

std::int64_t PlaceRecognizer::Impl::add(const std::vector<float>& descriptor,
                                        const std::optional<Eigen::Isometry3d>& T_world_sensor,
                                        double timestamp_s, std::optional<std::int64_t> frame_id,
                                        const data::Scan* scan) {
  // The describer's, not the map's: load() may be replacing the map on another thread.
  if (!reranking_.empty()) {
    fail(
        "{} ranks its places by their full {} rows, which a descriptor alone does not carry: "
        "add the scan",
        describer().name, reranking_.kind_name());
  }
  check_descriptor(descriptor, "the descriptor added");
  auto cloud = cloud_for(scan, policy());
  std::unique_lock lock(map_mutex_);
  return add_locked(descriptor, T_world_sensor, timestamp_s, frame_id, std::move(cloud), nullptr);
}

std::optional<VerificationCloud> PlaceRecognizer::Impl::cloud_for(const data::Scan* scan,
                                                                  const LoopPolicy& policy) {
  if (scan == nullptr || policy.verification.method == VerificationMethod::kNone) {
    return std::nullopt;
  }
  return verification_cloud(*scan, policy.verification.voxel_size_m);
}

std::int64_t PlaceRecognizer::Impl::add_locked(
    const std::vector<float>& descriptor, const std::optional<Eigen::Isometry3d>& T_world_sensor,
    double timestamp_s, std::optional<std::int64_t> frame_id,
    std::optional<VerificationCloud> cloud, const std::vector<float>* row) {
  if (descriptor.size() != map_.dimension()) {
    fail("a descriptor of {} values cannot join a map of {}-dimensional descriptors ({})",
         descriptor.size(), map_.dimension(), describer().name);
  }
  for (std::size_t j = 0; j < descriptor.size(); ++j) {
    if (!std::isfinite(descriptor[j])) fail("the descriptor holds {} at {}", descriptor[j], j);
  }
  check_entry(T_world_sensor, timestamp_s);
  MapEntry entry;
  entry.frame_id = frame_id.value_or(static_cast<std::int64_t>(map_.size()));
  entry.timestamp_s = timestamp_s;
  entry.T_world_sensor = T_world_sensor;
  if (map_.size() > 0) {
    entry.travelled_m =
        travelled_after(map_.entry(static_cast<std::int64_t>(map_.size()) - 1), T_world_sensor);
  }
  return map_.add(descriptor.data(), entry, std::move(cloud),
                  row != nullptr && !row->empty() ? row->data() : nullptr);
}

std::vector<Candidate> PlaceRecognizer::Impl::query(const std::vector<float>& descriptor,
                                                    const QueryContext& context) const {
  check_descriptor(descriptor, "the query descriptor");
  std::shared_lock lock(map_mutex_);
  return query_locked(descriptor, context, policy_, nullptr, nullptr);
}

std::vector<Candidate> PlaceRecognizer::Impl::query(const std::vector<float>& descriptor,
                                                    const QueryContext& context,
                                                    const LoopPolicy& policy) const {
  check_policy(policy);
  check_descriptor(descriptor, "the query descriptor");
  std::shared_lock lock(map_mutex_);
  return query_locked(descriptor, context, policy, nullptr, nullptr);
}

std::vector<Candidate> PlaceRecognizer::Impl::query_locked(
    const std::vector<float>& descriptor, const QueryContext& context, const LoopPolicy& policy,
    double* search_ms, const std::vector<float>* query_row) const {
  const auto start = std::chrono::steady_clock::now();
  if (descriptor.size() != map_.dimension()) {
    fail("a query descriptor of {} values for a map of {}-dimensional descriptors ({})",
         descriptor.size(), map_.dimension(), describer().name);
  }
  if (!std::isfinite(context.timestamp_s)) {
    fail("query timestamp {} is not a finite number of seconds", context.timestamp_s);
  }
  if (context.T_world_sensor && !finite_pose(*context.T_world_sensor)) {
    fail("the query's pose estimate holds a non-finite value");
  }
  const std::size_t n = map_.size();
  // The distance travelled at the query: the last entry's plus the step to the query.
  double travelled_now = 0;
  if (n > 0) {
    travelled_now =
        travelled_after(map_.entry(static_cast<std::int64_t>(n) - 1), context.T_world_sensor);
  }
  const bool gate = policy.radius_gate && context.T_world_sensor.has_value();
  // The policy's gates, applied by the map without visiting every entry (place_map.h).
  MapGates gates;
  gates.end_id = n > static_cast<std::size_t>(policy.exclude_recent_entries)
                     ? n - static_cast<std::size_t>(policy.exclude_recent_entries)
                     : 0;
  gates.latest_s = context.timestamp_s - policy.exclude_recent_s;
  if (policy.window_s > 0) gates.earliest_s = context.timestamp_s - policy.window_s;
  if (gate) {
    gates.radius = RadiusGate{context.T_world_sensor->translation(), policy.radius_m,
                              policy.drift_per_m, travelled_now};
  }
  // A re-ranking describer's keys fetch its candidates (as many as it re-ranks), its own
  // comparison orders them.
  const bool rerank = query_row != nullptr && map_.rerank_kind().has_value();
  std::size_t fetch = static_cast<std::size_t>(policy.top_k);
  if (rerank) fetch = std::max(fetch, rerank_candidates_);
  const auto neighbours = map_.search_gated(descriptor.data(), fetch, gates);
  std::vector<Candidate> out;
  for (const auto& neighbour : neighbours) {
    const MapEntry& e = map_.entry(neighbour.id);
    Candidate c;
    c.id = neighbour.id;
    c.frame_id = e.frame_id;
    c.descriptor_distance = neighbour.distance;
    c.pose_distance_m =
        context.T_world_sensor && e.T_world_sensor
            ? (context.T_world_sensor->translation() - e.T_world_sensor->translation()).norm()
            : kNaN;
    c.travelled_since_m = std::max(0.0, travelled_now - e.travelled_m);
    c.gate_radius_m = gate ? policy.radius_m + policy.drift_per_m * c.travelled_since_m : kNaN;
    if (rerank) {
      const PlaceComparison comparison =
          describer_->compare(query_row->data(), map_.rerank_row(neighbour.id));
      c.descriptor_distance = comparison.distance;
      c.yaw_deg = comparison.yaw_deg;
    }
    out.push_back(c);
  }
  if (rerank) {
    std::stable_sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) {
      return a.descriptor_distance < b.descriptor_distance ||
             (a.descriptor_distance == b.descriptor_distance && a.id < b.id);
    });
    if (out.size() > static_cast<std::size_t>(policy.top_k)) {
      out.resize(static_cast<std::size_t>(policy.top_k));
    }
  }
  if (search_ms != nullptr) *search_ms += milliseconds_since(start);
  return out;
}

LoopPolicy PlaceRecognizer::Impl::policy_for(const std::optional<Eigen::Isometry3d>& T_world_sensor,
                                             double timestamp_s) const {
  std::shared_lock lock(map_mutex_);
  if (!policy_.threshold) {
    fail(
        "process() needs an acceptance threshold: set loop.policy.threshold, or calibrate one "
        "with `lidarpr loop calibrate`");
  }
  check_entry(T_world_sensor, timestamp_s);
  return policy_;
}

std::optional<PlaceRecognizer::Impl::VerificationJob> PlaceRecognizer::Impl::decide_and_add(
    const std::vector<float>& descriptor, const std::vector<float>& row,
    const std::optional<Eigen::Isometry3d>& T_world_sensor, double timestamp_s,
    std::optional<std::int64_t> frame_id, std::optional<VerificationCloud> cloud,
    const LoopPolicy& policy, LoopDecision& decision) {
  std::optional<VerificationJob> job;
  std::unique_lock lock(map_mutex_);
  const auto candidates = query_locked(descriptor, {timestamp_s, T_world_sensor}, policy,
                                       &decision.times.search_ms, &row);
  if (!candidates.empty()) decision.candidate = candidates.front();
  const AcceptRuling ruling = accept_rule(candidates, policy);
  decision.reason = ruling.reason;
  decision.accepted = ruling.verdict == AcceptVerdict::kAccept;
  if (ruling.verdict == AcceptVerdict::kVerify) {
    auto attempts = verification_attempts(candidates, T_world_sensor, policy);
    if (attempts.empty()) {
      decision.reason = "verification: the candidate has no cloud (added without its scan)";
    } else {
      job.emplace();
      job->attempts = std::move(attempts);
      job->config = policy.verification;
      job->map_generation = map_generation_;
    }
  }
  decision.id =
      add_locked(descriptor, T_world_sensor, timestamp_s, frame_id, std::move(cloud), &row);
  return job;
}

LoopDecision PlaceRecognizer::Impl::hand_off(VerificationJob job, LoopDecision decision,
                                             const LoopPolicy& policy) {
  if (!policy.verification.asynchronous) {
    job.decision = std::move(decision);
    job.submitted = std::chrono::steady_clock::now();
    LoopDecision verified = run_verification(job);
    verified.process_ms = milliseconds_since(job.process_start);
    verified.decided_ms = verified.process_ms;
    return verified;
  }
  // process_ms is taken once, before the hand-over: the delivered copy carries the same.
  decision.pending = true;
  decision.process_ms = milliseconds_since(job.process_start);
  job.decision = decision;
  job.submitted = std::chrono::steady_clock::now();
  const auto capacity = static_cast<std::size_t>(policy.verification.queue_capacity);
  const bool queued = worker_.try_submit(
      [this, queued_job = std::move(job)] {
        try {
          deliver(run_verification(queued_job));
        } catch (...) {  // a task must not throw (it would end the process)
          spdlog::error("the verification of entry {} was lost (out of memory?)",
                        queued_job.decision.id);
        }
      },
      capacity);
  if (queued) return decision;
  decision.pending = false;
  decision.reason = fmt::format(
      "verification queue full ({} waiting): the candidate was rejected unverified", capacity);
  decision.process_ms = milliseconds_since(job.process_start);
  decision.decided_ms = decision.process_ms;
  return decision;
}

LoopDecision PlaceRecognizer::Impl::process(const data::Scan& scan,
                                            const std::optional<Eigen::Isometry3d>& T_world_sensor,
                                            double timestamp_s,
                                            std::optional<std::int64_t> frame_id) {
  const auto start = std::chrono::steady_clock::now();
  const LoopPolicy policy = policy_for(T_world_sensor, timestamp_s);
  LoopDecision decision;
  std::vector<float> row;
  const auto descriptor = describe(scan, &decision.times, row);
  const auto cloud_start = std::chrono::steady_clock::now();
  auto cloud = cloud_for(&scan, policy);
  decision.times.verify_ms += milliseconds_since(cloud_start);
  auto job = decide_and_add(descriptor, row, T_world_sensor, timestamp_s, frame_id,
                            std::move(cloud), policy, decision);
  if (job) {
    job->process_start = start;
    return hand_off(std::move(*job), std::move(decision), policy);
  }
  decision.process_ms = milliseconds_since(start);
  decision.decided_ms = decision.process_ms;
  return decision;
}

std::vector<PlaceRecognizer::Impl::VerificationAttempt>
PlaceRecognizer::Impl::verification_attempts(const std::vector<Candidate>& candidates,
                                             const std::optional<Eigen::Isometry3d>& T_world_sensor,
                                             const LoopPolicy& policy) const {
  const VerificationConfig& config = policy.verification;
  std::vector<VerificationAttempt> attempts;
  int registrations = 0;
  // Without an estimate, the describer's yaw is the one guess (relocalisation's budget).
  int budget = config.max_registrations;
  if (!T_world_sensor && config.max_registrations_from_yaw > 0 && !candidates.empty() &&
      candidates.front().yaw_deg) {
    budget = std::min(budget, config.max_registrations_from_yaw);
  }
  for (const Candidate& candidate : candidates) {
    if (static_cast<int>(attempts.size()) >= config.max_candidates || registrations >= budget) {
      break;
    }
    if (!(candidate.descriptor_distance < *policy.threshold)) break;  // nearest first
    const VerificationCloud* target = map_.cloud(candidate.id);
    if (target == nullptr || target->size() == 0) continue;
    const MapEntry& entry = map_.entry(candidate.id);
    VerificationAttempt attempt{candidate, {}};
    // The describer's own yaw (Scan Context's shift), at zero translation: the guess for a
    // revisit whose estimates cannot be trusted or do not exist.
    std::optional<Eigen::Isometry3d> from_yaw;
    if (candidate.yaw_deg) {
      from_yaw = Eigen::Isometry3d::Identity();
      from_yaw->linear() =
          Eigen::AngleAxisd(*candidate.yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ())
              .toRotationMatrix();
    }
    if (T_world_sensor && entry.T_world_sensor) {
      const Eigen::Isometry3d relative = entry.T_world_sensor->inverse() * *T_world_sensor;
      const bool trusted =
          policy.drift_per_m * candidate.travelled_since_m <= config.max_correspondence_m;
      if (trusted) {
        attempt.initial_T_candidate_query.push_back(relative);
      } else {
        // The drift may exceed the basin: the translation is unknown, the rotation drifts
        // less (and a revisit in the same direction needs none).
        Eigen::Isometry3d rotation_only = Eigen::Isometry3d::Identity();
        rotation_only.linear() = relative.linear();
        if (from_yaw) attempt.initial_T_candidate_query.push_back(*from_yaw);
        attempt.initial_T_candidate_query.push_back(rotation_only);
        if (!from_yaw) attempt.initial_T_candidate_query.push_back(Eigen::Isometry3d::Identity());
      }
    } else if (from_yaw) {
      attempt.initial_T_candidate_query.push_back(*from_yaw);
    } else {
      // Neither estimates (another session, not yet located) nor a yaw of the describer's:
      // the same heading, then the reverse one (a revisit mostly drives the road one way or
      // the other).
      Eigen::Isometry3d reversed = Eigen::Isometry3d::Identity();
      reversed.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      attempt.initial_T_candidate_query.push_back(Eigen::Isometry3d::Identity());
      attempt.initial_T_candidate_query.push_back(reversed);
    }
    const int left = budget - registrations;
    if (static_cast<int>(attempt.initial_T_candidate_query.size()) > left) {
      attempt.initial_T_candidate_query.resize(static_cast<std::size_t>(left));
    }
    registrations += static_cast<int>(attempt.initial_T_candidate_query.size());
    attempts.push_back(std::move(attempt));
  }
  return attempts;
}

LoopDecision PlaceRecognizer::Impl::run_verification(const VerificationJob& job) {
  LoopDecision decision = job.decision;
  const auto begin = std::chrono::steady_clock::now();
  decision.times.queue_ms =
      std::chrono::duration<double, std::milli>(begin - job.submitted).count();
  const auto& c = job.config;
  const auto reason_of = [&](const VerificationResult& v) {
    return !v.converged ? std::string("verification: the registration did not converge")
           : v.overlap < c.min_overlap
               ? fmt::format("verification: overlap {:.3f} < {:.3f}", v.overlap, c.min_overlap)
               : fmt::format("verification: fitness {:.4f} m^2 > {:.4f} m^2", v.fitness,
                             c.max_fitness);
  };
  try {
    const auto query = prepared_cloud(decision.id, c, job.map_generation);
    for (const VerificationAttempt& attempt : job.attempts) {
      const auto target = prepared_cloud(attempt.candidate.id, c, job.map_generation);
      for (const Eigen::Isometry3d& initial : attempt.initial_T_candidate_query) {
        auto result = verify(*query, *target, initial, c);
        ++decision.registrations;
        // The first attempt's result stands for a decision that none passes.
        if (result.accepted || !decision.verification) {
          decision.candidate = attempt.candidate;
          decision.verification = std::move(result);
          decision.accepted = decision.verification->accepted;
          decision.reason = decision.accepted ? std::string() : reason_of(*decision.verification);
        }
        if (decision.accepted) break;
      }
      if (decision.accepted) break;
    }
    if (!decision.accepted && decision.registrations > 1) {
      decision.reason += fmt::format(
          " (the nearest candidate's first; none of {} registrations over {} "
          "candidates passed)",
          decision.registrations, job.attempts.size());
    }
  } catch (const std::exception& error) {
    decision.accepted = false;
    decision.reason = fmt::format("verification failed: {}", error.what());
  }
  decision.times.verify_ms += milliseconds_since(begin);
  decision.pending = false;
  decision.decided_ms = milliseconds_since(job.process_start);
  return decision;
}

std::shared_ptr<const VerificationCloud> PlaceRecognizer::Impl::prepared_cloud(
    std::int64_t id, const VerificationConfig& config, std::uint64_t generation) {
  std::shared_ptr<const VerificationCloud> cloud;
  {
    std::shared_lock lock(map_mutex_);
    if (map_generation_ != generation) {
      fail("the map was replaced (load) before entry {} was verified", id);
    }
    cloud = map_.shared_cloud(id);
  }
  if (cloud == nullptr) fail("map entry {} has no verification cloud", id);
  const bool needs_normals =
      config.method == VerificationMethod::kFastGicp && cloud->normals.size() != cloud->xyz.size();
  if (!needs_normals) return cloud;
  VerificationCloud prepared;
  prepared.xyz = cloud->xyz;
  prepare_for_registration(prepared, config);
  auto kept = std::make_shared<const VerificationCloud>(std::move(prepared));
  std::unique_lock lock(map_mutex_);
  if (map_generation_ == generation) map_.replace_cloud(id, kept);
  return kept;
}

void PlaceRecognizer::Impl::deliver(LoopDecision decision) {
  std::function<void(const LoopDecision&)> callback;
  {
    std::lock_guard lock(delivered_mutex_);
    if (!on_verified_) {
      delivered_.push_back(std::move(decision));
      return;
    }
    callback = on_verified_;
    ++callbacks_running_;
  }
  try {
    callback(decision);
  } catch (const std::exception& error) {
    spdlog::error("the on_verified callback threw for entry {}: {}", decision.id, error.what());
  } catch (...) {
    spdlog::error("the on_verified callback threw for entry {} (not a std::exception)",
                  decision.id);
  }
  {
    std::lock_guard lock(delivered_mutex_);
    --callbacks_running_;
  }
  callback_done_.notify_all();
}

std::vector<LoopDecision> PlaceRecognizer::Impl::take_verified() {
  std::lock_guard lock(delivered_mutex_);
  std::vector<LoopDecision> out;
  out.swap(delivered_);
  return out;
}

void PlaceRecognizer::Impl::set_on_verified(std::function<void(const LoopDecision&)> callback) {
  std::unique_lock lock(delivered_mutex_);
  on_verified_ = std::move(callback);
  // The previous callback may be running on the worker: the caller may free what it uses
  // once this returns. (From the callback itself it is running, and waiting would hang.)
  if (!worker_.on_worker_thread()) {
    callback_done_.wait(lock, [this] { return callbacks_running_ == 0; });
  }
}

void PlaceRecognizer::Impl::wait_verified() {
  worker_.wait_idle();
}

std::size_t PlaceRecognizer::Impl::pending_verifications() const {
  return worker_.outstanding();
}

void PlaceRecognizer::Impl::save(
    const std::filesystem::path& dir,
    const std::function<void(const std::filesystem::path&)>& extra) const {
  std::shared_lock lock(map_mutex_);
  map_.save(dir, extra);
}

void PlaceRecognizer::Impl::set_poses(std::int64_t first,
                                      const std::vector<Eigen::Isometry3d>& poses) {
  std::unique_lock lock(map_mutex_);
  const auto n = static_cast<std::int64_t>(map_.size());
  const auto count = static_cast<std::int64_t>(poses.size());
  if (first < 0 || first + count > n) {
    fail("set_poses: entries {} .. {} do not exist (the map holds entries 0 to {})", first,
         first + count - 1, n - 1);
  }
  for (std::size_t k = 0; k < poses.size(); ++k) {
    if (!finite_pose(poses[k])) {
      fail("set_poses: the pose estimate for entry {} holds a non-finite value",
           first + static_cast<std::int64_t>(k));
    }
  }
  map_.set_poses(first, poses);
}

void PlaceRecognizer::Impl::load(const std::filesystem::path& dir) {
  wait_verified();  // their entries' ids belong to the map being replaced
  // The old map stays on error.
  PlaceMap loaded = PlaceMap::load(dir, describer(), index_config_, reranking_);
  const std::size_t without_cloud = loaded.entries_without_cloud();
  if (policy().verification.method != VerificationMethod::kNone && without_cloud > 0) {
    if (without_cloud == loaded.size()) {
      fail(
          "map {}: none of its {} entries has a verification cloud (no clouds.bin: a bank of "
          "`lidarpr export`, or a map saved without verification), so loop.policy.verification "
          "would reject every candidate: set loop.policy.verification.method none, or save the "
          "map with verification on",
          dir.string(), loaded.size());
    }
    spdlog::warn(
        "map {}: {} of its {} entries have no verification cloud; a candidate among them is "
        "rejected unverified",
        dir.string(), without_cloud, loaded.size());
  }
  std::unique_lock lock(map_mutex_);
  map_ = std::move(loaded);
  ++map_generation_;  // verifications queued since wait_verified() above refer to the old one
}

PlaceRecognizer::PlaceRecognizer(std::unique_ptr<ScanDescriber> describer, LoopPolicy policy,
                                 MapIndexConfig index)
    : impl_(std::make_unique<Impl>(std::move(describer), std::move(policy), std::move(index))) {}
PlaceRecognizer::~PlaceRecognizer() = default;

const DescriberIdentity& PlaceRecognizer::describer() const {
  return impl_->describer();
}
LoopPolicy PlaceRecognizer::policy() const {
  return impl_->policy();
}
void PlaceRecognizer::set_policy(const LoopPolicy& policy) {
  impl_->set_policy(policy);
}
std::size_t PlaceRecognizer::size() const {
  return impl_->size();
}
MapEntry PlaceRecognizer::entry(std::int64_t id) const {
  return impl_->entry(id);
}
std::vector<float> PlaceRecognizer::describe(const data::Scan& scan, StageTimes* times) {
  return impl_->describe(scan, times);
}
std::int64_t PlaceRecognizer::add(const data::Scan& scan,
                                  const std::optional<Eigen::Isometry3d>& T_world_sensor,
                                  double timestamp_s, std::optional<std::int64_t> frame_id) {
  return impl_->add(scan, T_world_sensor, timestamp_s, frame_id);
}
std::int64_t PlaceRecognizer::add(const std::vector<float>& descriptor,
                                  const std::optional<Eigen::Isometry3d>& T_world_sensor,
                                  double timestamp_s, std::optional<std::int64_t> frame_id,
                                  const data::Scan* scan) {
  return impl_->add(descriptor, T_world_sensor, timestamp_s, frame_id, scan);
}
std::vector<Candidate> PlaceRecognizer::query(const std::vector<float>& descriptor,
                                              const QueryContext& context) const {
  return impl_->query(descriptor, context);
}
std::vector<Candidate> PlaceRecognizer::query(const std::vector<float>& descriptor,
                                              const QueryContext& context,
                                              const LoopPolicy& policy) const {
  return impl_->query(descriptor, context, policy);
}
LoopDecision PlaceRecognizer::process(const data::Scan& scan,
                                      const std::optional<Eigen::Isometry3d>& T_world_sensor,
                                      double timestamp_s, std::optional<std::int64_t> frame_id) {
  return impl_->process(scan, T_world_sensor, timestamp_s, frame_id);
}
std::vector<LoopDecision> PlaceRecognizer::take_verified() {
  return impl_->take_verified();
}
void PlaceRecognizer::set_on_verified(std::function<void(const LoopDecision&)> callback) {
  impl_->set_on_verified(std::move(callback));
}
void PlaceRecognizer::wait_verified() {
  impl_->wait_verified();
}
std::size_t PlaceRecognizer::pending_verifications() const {
  return impl_->pending_verifications();
}
void PlaceRecognizer::save(const std::filesystem::path& dir,
                           const std::function<void(const std::filesystem::path&)>& extra) const {
  impl_->save(dir, extra);
}
void PlaceRecognizer::set_poses(std::int64_t first, const std::vector<Eigen::Isometry3d>& poses) {
  impl_->set_poses(first, poses);
}
void PlaceRecognizer::load(const std::filesystem::path& dir) {
  impl_->load(dir);
}

}  // namespace lidarpr::recognition
