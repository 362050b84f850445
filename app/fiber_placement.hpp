#pragma once
/// Random sequential addition of straight fibers into a cylindrical container: the first stage of
/// `fiberdem pack` (app/packing.hpp) and the benchmark beds (bench/).

#include <functional>
#include <random>
#include <vector>

#include "model/so3.hpp"

namespace fiberdem {

/// Random sequential addition of straight fibers into a cylinder about the z axis with a floor
/// at z = 0 (shared by the benchmark beds): uniform random centres in the cylinder, uniform
/// random directions; a fiber is accepted when its cap centres keep the caps inside the
/// container and none of its element capsules overlaps a placed one by more than max_overlap
/// (in radii). Deterministic for a given rng state.
struct FiberPlacement {
  int fibers = 0;
  int elements_per_fiber = 1;
  double radius = 0.0;            ///< m
  double axis_length = 0.0;       ///< m, cap centre to cap centre (overall length - 2 radius)
  double container_radius = 0.0;  ///< m
  double height = 0.0;            ///< m, the caps stay below z = height
  double max_overlap = 0.0;       ///< fiber radii (walls: the same tolerance below and outside)
};

struct PlacedFiber {
  Vec3 start, end;  ///< axis ends (cap centres), m
};

/// Places p.fibers fibers, drawing from rng; on_placed(i) is called right after fiber i is
/// accepted (so a caller may draw more from the same rng). Throws std::runtime_error after
/// 1000 attempts per fiber (+ 1e5) without success.
std::vector<PlacedFiber> place_random_fibers(const FiberPlacement& p, std::mt19937_64& rng,
                                             const std::function<void(int)>& on_placed = {});

}  // namespace fiberdem
