#pragma once
/// \file
/// Controlled differences between sessions over one world: parked objects moved or
/// removed, tree crowns grown, thinned or bare (season), buildings removed and
/// construction sites added, and moving pedestrians and vehicles. Each object draws from
/// its own stream (derived from its id), so enabling one kind of change never alters
/// another kind.

#include <vector>

#include "core/rng.h"
#include "sim/geometry.h"
#include "sim/sim_config.h"
#include "sim/world_builder.h"

namespace lidarpr::sim {

/// The static primitives a session sees: the base world with `session`'s changes.
std::vector<Primitive> apply_session_changes(const WorldModel& world, const SessionConfig& session,
                                             Rng rng);

/// A pedestrian or vehicle moving along the road.
struct DynamicAgent {
  bool vehicle = false;
  double s0 = 0;       ///< Arc length at time 0 [m]
  double lateral = 0;  ///< Left of the centre line [m]
  double speed = 0;    ///< Along the road [m/s], negative = against its direction
  float reflectivity = 0.3f;
};

/// `session.dynamic_density` agents per 100 m of road.
std::vector<DynamicAgent> make_dynamic_agents(const WorldModel& world, const SessionConfig& session,
                                              Rng rng);

/// The agents' primitives at `time` [s] whose centre lies between `min_radius` and
/// `max_radius` of `sensor_xy` (agents nearer than min_radius would enclose the sensor).
std::vector<Primitive> dynamic_primitives(const std::vector<DynamicAgent>& agents,
                                          const WorldModel& world, double time,
                                          const Eigen::Vector2d& sensor_xy, double min_radius,
                                          double max_radius);

}  // namespace lidarpr::sim
