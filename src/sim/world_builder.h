#pragma once
/// \file
/// Procedural worlds built along a road centre line, deterministic from a seed.
/// Outdoor: undulating terrain, buildings with gaps and setbacks, trees, poles, signs,
/// fences and parked cars, instantiated from a few street-block templates so that
/// different places look alike. Warehouse: a hall (walls with doors, roof, columns,
/// shelving aisles, pallets, forklifts) and an open yard outside it.
/// Sessions derive controlled changes from the base world (world_changes.h).

#include <cstdint>
#include <vector>

#include "core/rng.h"
#include "sim/geometry.h"
#include "sim/path.h"
#include "sim/sim_config.h"
#include "sim/terrain.h"
#include "sim/world.h"

namespace lidarpr::sim {

struct WorldModel {
  Terrain terrain = Terrain::flat();
  GroundStyle ground;
  std::vector<Primitive> primitives;  ///< The base world; parts of an object are consecutive
  std::vector<Primitive> reserve;     ///< Construction a changed session may add (free spots)
  double road_half_width = 3.5;       ///< [m]
};

/// Builds the base world of `preset` along `road` (`road_width` in metres; `variety`
/// street-block templates).
WorldModel build_world(WorldPreset preset, const Path& road, double road_width, int variety,
                       Rng rng);

}  // namespace lidarpr::sim
