#pragma once
/// \file
/// YAML binding of the pose graph's settings (section `pose_graph`): the solver and the edge
/// noise models of `lidarpr loop --optimize`.

#include "config/schema.h"
#include "posegraph/pose_graph_config.h"

namespace lidarpr::config {

template <>
struct SchemaOf<posegraph::PoseGraphConfig> {
  static void describe(Fields<posegraph::PoseGraphConfig>& f) {
    using C = posegraph::PoseGraphConfig;
    f.add_enum("loop_loss", &C::loop_loss,
               {{"cauchy", posegraph::LoopLoss::kCauchy},
                {"huber", posegraph::LoopLoss::kHuber},
                {"none", posegraph::LoopLoss::kNone}},
               "robust loss of the loop edges: cauchy (a false closure's pull fades), huber, or "
               "none (squared: one false closure bends the graph)");
    f.add("loop_loss_scale", &C::loop_loss_scale,
          "scale of the loop loss, in standard deviations of a closure's whitened error")
        .greater_than(0.0);
    f.add("max_iterations", &C::max_iterations, "Levenberg-Marquardt iterations per optimisation")
        .min(1);
    f.add("max_time_s", &C::max_time_s, "wall-time budget of one optimisation [s] (0 = none)")
        .min(0.0);
  }
};

template <>
struct SchemaOf<posegraph::OdometryNoiseModel> {
  static void describe(Fields<posegraph::OdometryNoiseModel>& f) {
    using C = posegraph::OdometryNoiseModel;
    f.add("translation_per_m", &C::translation_per_m,
          "sigma of each translation axis per metre of the step [m/m]")
        .min(0.0);
    f.add("rotation_deg_per_m", &C::rotation_deg_per_m,
          "sigma of each rotation axis per metre of the step [deg/m]")
        .min(0.0);
    f.add("min_translation_m", &C::min_translation_m, "sigma of a step of no length [m]")
        .greater_than(0.0);
    f.add("min_rotation_deg", &C::min_rotation_deg, "rotation sigma of a step of no length [deg]")
        .greater_than(0.0);
  }
};

template <>
struct SchemaOf<posegraph::ClosureNoiseModel> {
  static void describe(Fields<posegraph::ClosureNoiseModel>& f) {
    using C = posegraph::ClosureNoiseModel;
    f.add("min_translation_m", &C::min_translation_m,
          "a closure's translation sigma is sqrt(fitness), at least this [m]")
        .greater_than(0.0);
    f.add("lever_m", &C::lever_m, "its rotation sigma is the translation sigma over this lever [m]")
        .greater_than(0.0);
  }
};

template <>
struct SchemaOf<posegraph::PoseGraphSettings> {
  static void describe(Fields<posegraph::PoseGraphSettings>& f) {
    using C = posegraph::PoseGraphSettings;
    f.add("optimize", &C::optimize,
          "`lidarpr loop`: build the pose graph of the replay and optimise it after every "
          "accepted closure (as --optimize)");
    f.add("solver", &C::solver, "the optimiser and the robust loss of the loop edges");
    f.add("odometry", &C::odometry, "uncertainty of the odometry edges");
    f.add("closure", &C::closure, "uncertainty of a verified closure from its fit");
    f.add("inject_false_closures", &C::inject_false_closures,
          "false closures added on purpose, to measure what the robust loss survives")
        .min(0);
  }
};

}  // namespace lidarpr::config
