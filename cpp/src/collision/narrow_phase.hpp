// FCL behind the collision code (private to cpp/src/collision): shapes
// turned into FCL geometry with a bounding sphere, and the narrow phase of
// one posed pair.
#pragma once

#include <memory>

#include <Eigen/Geometry>
#include <fcl/geometry/collision_geometry.h>

#include "tetherplan/collision/shape.hpp"

namespace tetherplan {

using Geometry = fcl::CollisionGeometry<double>;

// FCL geometry for `shape`, and its bounding sphere (center in the shape
// frame, radius). Throws std::invalid_argument for sizes that are not
// positive and finite, or a mesh without vertices, triangles or with bad
// indices.
std::shared_ptr<Geometry> makeGeometry(const Shape& shape, Eigen::Vector3d& center, double& radius);

// Narrow phase of one pair: collision first (exact boolean), then the
// distance only when apart.
DistanceAnswer pairDistance(const Geometry* ga, const Eigen::Isometry3d& ta, const Geometry* gb,
                            const Eigen::Isometry3d& tb);

}  // namespace tetherplan
