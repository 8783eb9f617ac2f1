// Streams the scans of a KITTI-format sequence through lidarpr's online recognizer and prints
// the loop closures it accepts, each verified geometrically (lidarpr's GICP) in the
// recognizer's worker thread while the scans keep coming. What a SLAM system does with
// lidarpr, without CLI: the recognizer built in code, or from an experiment's YAML config.
//   loop_closure <backbone.pt> <sequence folder: velodyne/*.bin, poses.txt, times.txt>
//                <threshold> [checkpoint]
//   loop_closure --config <experiment.yaml> <sequence folder> [checkpoint]
// (poses.txt: KITTI 3x4 LiDAR poses, one line per scan, standing in for odometry. With a
// config: its model, loop.policy, loop.index and dataset.sensor; the threshold is
// loop.policy.threshold or the one `lidarpr loop calibrate` wrote.)
#include <lidarpr/core/memory.h>
#include <lidarpr/data/poses.h>
#include <lidarpr/data/scan_listing.h>
#include <lidarpr/data/scan_readers.h>
#include <lidarpr/data/sensor_model.h>
#include <lidarpr/recognition/model_scan_describer.h>
#include <lidarpr/recognition/place_recognizer.h>
#include <lidarpr/recognizer_factory/recognizer_factory.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

namespace rec = lidarpr::recognition;

// The recognizer of the paper's defaults (BEV, mean+std head, CPU) and fast_gicp verification
// off the sensor's path.
std::unique_ptr<rec::PlaceRecognizer> recognizer_in_code(const char* backbone, double threshold,
                                                         const char* checkpoint) {
  rec::ModelDescriberOptions options;
  options.model.backbone = backbone;
  options.model.device = "cpu";
  options.model.head.type = lidarpr::model::HeadType::kMeanStd;
  if (checkpoint != nullptr) options.checkpoint = checkpoint;
  options.sensor = lidarpr::data::sensor_model_preset("hdl64e");
  rec::LoopPolicy policy;
  policy.exclude_recent_s = 3.0;
  policy.threshold = threshold;
  policy.verification.method = rec::VerificationMethod::kFastGicp;
  return std::make_unique<rec::PlaceRecognizer>(std::make_unique<rec::ModelScanDescriber>(options),
                                                policy);
}

int main(int argc, char** argv) {
  const bool from_config = argc > 1 && std::string(argv[1]) == "--config";
  if (argc < 4) {
    std::fprintf(stderr,
                 "usage: %s <backbone.pt> <sequence folder> <threshold> [checkpoint]\n"
                 "       %s --config <experiment.yaml> <sequence folder> [checkpoint]\n",
                 argv[0], argv[0]);
    return 2;
  }
  lidarpr::retain_freed_memory();  // per-scan buffers stay in the process
  try {
    const std::filesystem::path folder = argv[from_config ? 3 : 2];
    const char* checkpoint = argc > 4 ? argv[4] : nullptr;
    const auto recognizer =
        from_config ? lidarpr::recognizer_factory::make_recognizer(
                          argv[2], {}, checkpoint ? checkpoint : std::filesystem::path())
                    : recognizer_in_code(argv[1], std::atof(argv[3]), checkpoint);
    // The verdicts arrive on the worker's thread; a SLAM system adds its loop edge here.
    recognizer->set_on_verified([](const rec::LoopDecision& d) {
      if (!d.accepted) return;
      const auto& T = d.verification->T_candidate_query;
      std::printf(
          "loop closure: scan %lld -> scan %lld (distance %.4f, overlap %.2f, "
          "x %.2f m y %.2f m yaw %.1f deg, decided after %.0f ms)\n",
          static_cast<long long>(d.id), static_cast<long long>(d.candidate->id),
          d.candidate->descriptor_distance, d.verification->overlap, T.translation().x(),
          T.translation().y(), std::atan2(T.linear()(1, 0), T.linear()(0, 0)) * 180.0 / M_PI,
          d.decided_ms);
    });

    const auto scans = lidarpr::data::list_scan_files(folder / "velodyne", ".bin", "scan folder");
    const auto poses = lidarpr::data::read_kitti_poses(folder / "poses.txt");
    const auto times = lidarpr::data::read_kitti_times(folder / "times.txt");
    const auto started = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < scans.size() && i < poses.size() && i < times.size(); ++i) {
      // As a sensor delivers them: each scan at its time stamp after the first, so the worker
      // verifies while the next scan is on its way (fed as fast as they are read, a loaded
      // machine fills the verification queue and rejects candidates unverified).
      std::this_thread::sleep_until(started + std::chrono::duration<double>(times[i] - times[0]));
      // Returns at once: a candidate below the threshold is verified in the worker.
      recognizer->process(lidarpr::data::read_kitti_scan(scans[i]), poses[i], times[i]);
    }
    recognizer->wait_verified();
    std::printf("%zu scans, map of %zu places\n", scans.size(), recognizer->size());
  } catch (const std::exception& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
    return 1;
  }
  return 0;
}
