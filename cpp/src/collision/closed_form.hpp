// Closed-form geometry of segments and oriented boxes (private to
// cpp/src/collision): the exact distances and separations the scene decides
// capsules, spheres and boxes with, and bounds other shapes with.
#pragma once

#include <Eigen/Core>

namespace tetherplan {

// Squared distance between segments p1-q1 and p2-q2 (either may be a point).
double segmentSegmentDistance2(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1,
                               const Eigen::Vector3d& p2, const Eigen::Vector3d& q2);

// Squared distance from segment a-b to the box |x_i| <= half_i, both given
// in the box's frame; 0 when they meet.
double segmentBoxDistance2(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& half);

// The largest separation of two oriented boxes over the 15 axes of the
// separating-axis theorem (centres c, rotations r whose columns are the box
// axes, half sizes h). Positive: the boxes are apart by at least that much;
// not positive: they intersect (the axes decide boxes exactly).
double boxBoxSeparation(const Eigen::Vector3d& ca, const Eigen::Matrix3d& ra, const Eigen::Vector3d& ha,
                        const Eigen::Vector3d& cb, const Eigen::Matrix3d& rb, const Eigen::Vector3d& hb);

}  // namespace tetherplan
