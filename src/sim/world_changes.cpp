#include "sim/world_changes.h"

#include <algorithm>
#include <cmath>

namespace lidarpr::sim {

std::vector<Primitive> apply_session_changes(const WorldModel& world, const SessionConfig& session,
                                             Rng rng) {
  const double change = session.change;
  const Rng parked_rng = rng.derive("parked"), vegetation_rng = rng.derive("vegetation"),
            construction_rng = rng.derive("construction");
  std::vector<Primitive> out;
  out.reserve(world.primitives.size() + world.reserve.size());
  const auto& all = world.primitives;
  for (std::size_t begin = 0; begin < all.size();) {
    std::size_t end = begin + 1;
    while (end < all.size() && all[end].object == all[begin].object) ++end;
    const Category category = all[begin].category;
    const std::uint32_t object = all[begin].object;
    if (category == Category::kParked && session.parked && change > 0) {
      Rng r = parked_rng.derive(object);
      const double u = r.uniform();
      const double shift = (r.bernoulli(0.5) ? 1.0 : -1.0) * r.uniform(1.5, 6.0);
      if (u < 0.45 * change) {
        begin = end;  // removed
        continue;
      }
      if (u < 0.8 * change) {  // moved along its own axis (along the kerb or the aisle)
        const double yaw = all[begin].yaw;
        for (std::size_t i = begin; i < end; ++i) {
          Primitive p = all[i];
          p.center += shift * Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0);
          out.push_back(p);
        }
        begin = end;
        continue;
      }
    } else if (category == Category::kTrunk && session.vegetation && change > 0) {
      Rng r = vegetation_rng.derive(object);
      const bool bare = r.uniform() < 0.25 * change;
      const double scale = 1.0 + change * r.uniform(-0.5, 0.35);
      for (std::size_t i = begin; i < end; ++i) {
        Primitive p = all[i];
        if (p.category == Category::kCrown) {
          if (bare) continue;
          const double bottom = p.center.z() - p.half.z();
          p.half *= scale;
          p.center.z() = bottom + p.half.z();  // the crown keeps sitting on its trunk
          // Foliage thickens as a crown grows and thins as it loses leaves.
          p.fill = static_cast<float>(std::clamp(p.fill * scale, 0.1, 0.9));
        }
        out.push_back(p);
      }
      begin = end;
      continue;
    } else if (category == Category::kFoliage && session.vegetation && change > 0) {
      // Hedges trimmed or overgrown, grass mown or grown: the same volume, denser or sparser.
      Rng r = vegetation_rng.derive(object);
      const double scale = 1.0 + change * r.uniform(-0.6, 0.4);
      for (std::size_t i = begin; i < end; ++i) {
        Primitive p = all[i];
        p.fill = static_cast<float>(std::clamp(p.fill * scale, 0.05, 0.9));
        out.push_back(p);
      }
      begin = end;
      continue;
    } else if ((category == Category::kBuilding || category == Category::kRack) &&
               session.construction && change > 0) {
      Rng r = construction_rng.derive(object);
      if (r.uniform() < 0.2 * change) {
        begin = end;  // demolished
        continue;
      }
    }
    out.insert(out.end(), all.begin() + static_cast<std::ptrdiff_t>(begin),
               all.begin() + static_cast<std::ptrdiff_t>(end));
    begin = end;
  }
  if (session.construction && change > 0) {
    const auto& reserve = world.reserve;
    for (std::size_t begin = 0; begin < reserve.size();) {
      std::size_t end = begin + 1;
      while (end < reserve.size() && reserve[end].object == reserve[begin].object) ++end;
      Rng r = construction_rng.derive(reserve[begin].object);
      if (r.uniform() < 0.4 * change) {
        out.insert(out.end(), reserve.begin() + static_cast<std::ptrdiff_t>(begin),
                   reserve.begin() + static_cast<std::ptrdiff_t>(end));
      }
      begin = end;
    }
  }
  return out;
}

std::vector<DynamicAgent> make_dynamic_agents(const WorldModel& world, const SessionConfig& session,
                                              Rng rng) {
  std::vector<DynamicAgent> agents;
  const Path& road = world.ground.road;
  const auto count =
      static_cast<std::size_t>(std::llround(session.dynamic_density * road.length() / 100.0));
  const double half = world.road_half_width;
  for (std::size_t i = 0; i < count; ++i) {
    DynamicAgent agent;
    agent.vehicle = rng.bernoulli(0.4);
    agent.s0 = rng.uniform(0, road.length());
    const bool forward = rng.bernoulli(0.5);
    if (agent.vehicle) {
      // Right-hand traffic: forward vehicles in the right lane.
      agent.lateral = (forward ? -0.5 : 0.5) * half + rng.uniform(-0.3, 0.3);
      agent.speed = (forward ? 1 : -1) * rng.uniform(4, 12);
      agent.reflectivity = static_cast<float>(rng.uniform(0.2, 0.8));
    } else {
      const bool indoor = world.ground.indoor;
      agent.lateral = (rng.bernoulli(0.5) ? 1 : -1) *
                      (indoor ? rng.uniform(0.3, half - 0.3) : half + rng.uniform(0.6, 2.6));
      agent.speed = (forward ? 1 : -1) * rng.uniform(0.7, 1.7);
      agent.reflectivity = static_cast<float>(rng.uniform(0.2, 0.5));
    }
    agents.push_back(agent);
  }
  return agents;
}

std::vector<Primitive> dynamic_primitives(const std::vector<DynamicAgent>& agents,
                                          const WorldModel& world, double time,
                                          const Eigen::Vector2d& sensor_xy, double min_radius,
                                          double max_radius) {
  std::vector<Primitive> out;
  const Path& road = world.ground.road;
  const double length = road.length();
  for (const auto& agent : agents) {
    double s = agent.s0 + agent.speed * time;
    if (!road.closed()) {  // bounce between the ends of an open road
      s = std::fmod(s, 2 * length);
      if (s < 0) s += 2 * length;
      if (s > length) s = 2 * length - s;
    }
    const double heading = road.heading(s);
    const Eigen::Vector2d xy =
        road.point(s) + agent.lateral * Eigen::Vector2d(-std::sin(heading), std::cos(heading));
    const double distance = (xy - sensor_xy).norm();
    if (distance < min_radius || distance > max_radius) continue;
    const double ground = world.terrain.height(xy.x(), xy.y());
    Primitive p;
    p.category = Category::kDynamic;
    p.reflectivity = agent.reflectivity;
    if (agent.vehicle) {
      p.shape = Shape::kBox;
      p.yaw = heading;
      p.center = Eigen::Vector3d(xy.x(), xy.y(), ground + 0.75);
      p.half = Eigen::Vector3d(2.2, 0.9, 0.45);
      out.push_back(p);
      p.center.z() = ground + 1.5;
      p.half = Eigen::Vector3d(1.1, 0.8, 0.32);
      p.reflectivity = 0.15f;
      out.push_back(p);
    } else {
      p.shape = Shape::kCylinder;
      p.center = Eigen::Vector3d(xy.x(), xy.y(), ground + 0.85);
      p.half = Eigen::Vector3d(0.25, 0.25, 0.85);
      out.push_back(p);
    }
  }
  return out;
}

}  // namespace lidarpr::sim
