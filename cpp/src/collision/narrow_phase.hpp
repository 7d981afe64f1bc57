// The narrow phase behind the collision code (private to cpp/src/collision):
// shapes turned into FCL geometry with a bounding sphere, one posed pair's
// contact (the conservative volumes first, FCL where they leave it open)
// and distance (FCL).
#pragma once

#include <cstdint>
#include <memory>

#include <Eigen/Geometry>
#include <fcl/geometry/collision_geometry.h>

#include "tetherplan/collision/shape.hpp"
#include "tetherplan/collision/volumes.hpp"

namespace tetherplan {

using Geometry = fcl::CollisionGeometry<double>;

// FCL geometry for `shape`, and its bounding sphere (center in the shape
// frame, radius). Throws std::invalid_argument for sizes that are not
// positive and finite, or a mesh without vertices, triangles or with bad
// indices.
std::shared_ptr<Geometry> makeGeometry(const Shape& shape, Eigen::Vector3d& center, double& radius);

// Contact of one posed pair: `volumes_*` are the shapes' volumes already
// posed; FCL's collide decides only what they leave open (counted in
// `exact_calls`).
bool pairCollides(const Geometry* ga, const Volumes& volumes_a, const Eigen::Isometry3d& ta, const Geometry* gb,
                  const Volumes& volumes_b, const Eigen::Isometry3d& tb, std::uint64_t& exact_calls);

// pairCollides, answered as a lower bound on the pair's distance: -1 when
// they collide, otherwise at least 0 and at most their true distance (0
// where the volumes left the pair to FCL, which answers only yes or no);
// the first bound found of at least `enough` is answered as it is.
double pairClearance(const Geometry* ga, const Volumes& volumes_a, const Eigen::Isometry3d& ta, const Geometry* gb,
                     const Volumes& volumes_b, const Eigen::Isometry3d& tb, double enough,
                     std::uint64_t& exact_calls);

// Narrow phase of one pair: collision first (exact boolean), then the
// distance only when apart.
DistanceAnswer pairDistance(const Geometry* ga, const Eigen::Isometry3d& ta, const Geometry* gb,
                            const Eigen::Isometry3d& tb);

}  // namespace tetherplan
