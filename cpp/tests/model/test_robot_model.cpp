// RobotModel and ArmChain against KDL's own solvers on the NEXTAGE URDF.
#include <gtest/gtest.h>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/treefksolverpos_recursive.hpp>

#include "tetherplan/util/rng.hpp"
#include "tetherplan/model/robot_model.hpp"

using namespace tetherplan;

namespace {

const std::string kNextage = std::string(TETHERPLAN_MODELS_DIR) + "/nextage/nextage.urdf";

RobotModel nextageWithArms() {
  RobotModel model = RobotModel::fromUrdfFile(kNextage);
  model.addArm("right", "CHEST_JOINT0_Link", "RARM_TCP");
  model.addArm("left", "CHEST_JOINT0_Link", "LARM_TCP");
  return model;
}

ArmVector randomQ(const ArmChain& arm, Rng& rng) {
  ArmVector q(arm.dof());
  for (int j = 0; j < arm.dof(); ++j) q[j] = rng.uniform(arm.lower()[j], arm.upper()[j]);
  return q;
}

}  // namespace

TEST(RobotModel, LoadsNextageTree) {
  RobotModel model = nextageWithArms();
  EXPECT_EQ(model.rootLink(), "BASE");
  EXPECT_TRUE(model.hasLink("RARM_TCP"));
  EXPECT_EQ(model.arm("right").dof(), 6);
  EXPECT_EQ(model.arm("left").jointNames().front(), "LARM_JOINT0");
  // waist + 2 head + 2x6 arm + 2x2 finger joints
  EXPECT_EQ(model.movableJointNames().size(), 1u + 2u + 12u + 4u);
}

TEST(RobotModel, ArmFkMatchesKdlChainSolver) {
  RobotModel model = nextageWithArms();
  Rng rng(7);
  for (const std::string arm_name : {"right", "left"}) {
    const ArmChain& arm = model.arm(arm_name);
    KDL::ChainFkSolverPos_recursive kdl_fk(arm.kdlChain());
    for (int trial = 0; trial < 300; ++trial) {
      const ArmVector q = randomQ(arm, rng);
      KDL::JntArray jq(arm.dof());
      for (int j = 0; j < arm.dof(); ++j) jq(j) = q[j];
      KDL::Frame frame;
      ASSERT_GE(kdl_fk.JntToCart(jq, frame), 0);
      const Eigen::Isometry3d expected = arm.basePose() * toEigen(frame);
      const Eigen::Isometry3d got = arm.fk(q.data());
      EXPECT_LT((got.matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

TEST(RobotModel, JacobianMatchesKdlAndFiniteDifferences) {
  RobotModel model = nextageWithArms();
  Rng rng(11);
  const ArmChain& arm = model.arm("right");
  KDL::ChainJntToJacSolver kdl_jac(arm.kdlChain());
  for (int trial = 0; trial < 100; ++trial) {
    const ArmVector q = randomQ(arm, rng);
    Eigen::Isometry3d tip;
    ArmJacobian jac;
    arm.fkWithJacobian(q.data(), tip, jac);
    // KDL's Jacobian is in the chain base frame, referenced at the tip.
    KDL::JntArray jq(arm.dof());
    for (int j = 0; j < arm.dof(); ++j) jq(j) = q[j];
    KDL::Jacobian kj(arm.dof());
    ASSERT_GE(kdl_jac.JntToJac(jq, kj), 0);
    const Eigen::Matrix3d base_rot = arm.basePose().linear();
    for (int j = 0; j < arm.dof(); ++j) {
      Eigen::Vector3d lin(kj(0, j), kj(1, j), kj(2, j)), ang(kj(3, j), kj(4, j), kj(5, j));
      EXPECT_LT((jac.block<3, 1>(0, j) - base_rot * lin).norm(), 1e-12);
      EXPECT_LT((jac.block<3, 1>(3, j) - base_rot * ang).norm(), 1e-12);
    }
    // Central differences of FK, an independent check of both.
    const double h = 1e-6;
    for (int j = 0; j < arm.dof(); ++j) {
      ArmVector qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      const Eigen::Isometry3d tp = arm.fk(qp.data()), tm = arm.fk(qm.data());
      const Eigen::Vector3d v = (tp.translation() - tm.translation()) / (2 * h);
      const Eigen::Vector3d w = poseError(tm, tp).tail<3>() / (2 * h);
      EXPECT_LT((jac.block<3, 1>(0, j) - v).norm(), 1e-6);
      EXPECT_LT((jac.block<3, 1>(3, j) - w).norm(), 1e-6);
    }
  }
}

TEST(RobotModel, LinkPosesMatchKdlTreeSolver) {
  RobotModel model = nextageWithArms();
  KDL::TreeFkSolverPos_recursive tree_fk(model.tree());
  Rng rng(3);
  const auto& names = model.movableJointNames();
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd q(names.size());
    for (size_t i = 0; i < names.size(); ++i) {
      const JointInfo& info = model.joint(names[i]);
      q[i] = rng.uniform(info.lower, info.upper);
    }
    std::vector<Eigen::Isometry3d> poses;
    model.linkPoses(q, poses);
    // KDL orders tree joints by its own (name-sorted) segment map.
    KDL::JntArray jq(model.tree().getNrOfJoints());
    for (const auto& entry : model.tree().getSegments()) {
      const KDL::TreeElement& element = entry.second;
      const KDL::Joint& joint = element.segment.getJoint();
      if (joint.getType() == KDL::Joint::Fixed) continue;
      jq(element.q_nr) = q[model.movableJointIndex(joint.getName())];
    }
    for (size_t l = 0; l < model.linkNames().size(); ++l) {
      KDL::Frame frame;
      ASSERT_GE(tree_fk.JntToCart(jq, frame, model.linkNames()[l]), 0);
      EXPECT_LT((poses[l].matrix() - toEigen(frame).matrix()).cwiseAbs().maxCoeff(), 1e-12)
          << model.linkNames()[l];
    }
  }
}

TEST(RobotModel, FixedJointRePosesArmBase) {
  RobotModel model = nextageWithArms();
  const Eigen::Vector3d before = model.arm("right").basePose().translation();
  model.setJointPosition("CHEST_JOINT0", 0.5);
  const Eigen::Isometry3d base = model.arm("right").basePose();
  EXPECT_LT((base.translation() - before).norm(), 1e-12);  // waist turns about its own axis
  EXPECT_NEAR(Eigen::AngleAxisd(base.linear()).angle(), 0.5, 1e-12);
}

TEST(RobotModel, ManipulabilityAndPenalty) {
  RobotModel model = nextageWithArms();
  const ArmChain& arm = model.arm("right");
  ArmVector q = ArmVector::Zero(6);
  q[2] = -1.5;
  q[4] = 0.5;
  const double m = arm.manipulability(q.data());
  EXPECT_GT(m, 0.0);
  const double p = arm.jointLimitPenalty(q.data());
  EXPECT_GT(p, 0.0);
  EXPECT_LE(p, 1.0);
  EXPECT_NEAR(arm.penalizedManipulability(q.data()), m * p, 1e-15);
  q[2] = arm.upper()[2];  // at a limit the penalty vanishes
  EXPECT_EQ(arm.jointLimitPenalty(q.data()), 0.0);
}

TEST(RobotModel, ErrorsNameTheProblem) {
  try {
    RobotModel::fromUrdfFile("/nonexistent/robot.urdf");
    FAIL() << "no exception";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos);
  }
  try {
    RobotModel::fromUrdfString("<robot name='x'><link name='a'/><joint name='j' type='revolute'>"
                               "<parent link='a'/><child link='missing'/></joint></robot>",
                               "broken.urdf");
    FAIL() << "no exception";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.urdf"), std::string::npos);
  }
  RobotModel model = RobotModel::fromUrdfFile(kNextage);
  try {
    model.addArm("right", "CHEST_JOINT0_Link", "NO_SUCH_LINK");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("NO_SUCH_LINK"), std::string::npos);
  }
  EXPECT_THROW(model.addArm("up", "RARM_TCP", "CHEST_JOINT0_Link"), std::invalid_argument);
  EXPECT_THROW(model.arm("middle"), std::invalid_argument);
  EXPECT_THROW(model.setJointPosition("HEAD_JOINT0", 5.0), std::invalid_argument);
}

// Updating the link poses after some joints moved gives every link, to the
// last bit, the pose a full recomputation gives, and names the links that moved.
TEST(RobotModel, UpdatedLinkPosesEqualRecomputedOnes) {
  const RobotModel model = nextageWithArms();
  Rng rng(31);
  Eigen::VectorXd previous = model.jointPositions(), q = previous;
  std::vector<Eigen::Isometry3d> updated, full;
  model.linkPoses(previous, updated);
  std::vector<char> moved;
  std::vector<Eigen::Isometry3d> before = updated;
  int unmoved = 0;
  for (int k = 0; k < 200; ++k) {
    // Move one to three random joints.
    const int count = 1 + static_cast<int>(rng.uniform() * 3);
    for (int c = 0; c < count; ++c) q[static_cast<int>(rng.uniform() * q.size()) % q.size()] = rng.uniform(-2.0, 2.0);
    model.updateLinkPoses(q, previous, updated, moved);
    model.linkPoses(q, full);
    for (size_t l = 0; l < full.size(); ++l) {
      ASSERT_TRUE(updated[l].matrix() == full[l].matrix()) << model.linkNames()[l];
    }
    // A link that did not move keeps its pose from before.
    for (size_t l = 0; l < full.size(); ++l) {
      if (!moved[l]) ASSERT_TRUE(before[l].matrix() == full[l].matrix()) << model.linkNames()[l];
    }
    before = full;
    for (char m : moved) unmoved += !m;
    previous = q;
  }
  EXPECT_GT(unmoved, 1000);  // most steps leave most links where they were
}

// The reach of a joint: the lengths of the steps from its axis down to each
// link it moves, with the full travel of a prismatic joint on the way, by
// hand on a small arm; and never shorter than the true distance from the
// axis on NEXTAGE's arms, in random configurations.
TEST(RobotModel, JointReachBoundsTheDistanceFromTheAxis) {
  const RobotModel small = RobotModel::fromUrdfString(
      "<robot name='small'><link name='base'/><link name='l1'/><link name='l2'/><link name='l3'/>"
      "<link name='tip'/>"
      "<joint name='j1' type='revolute'><parent link='base'/><child link='l1'/>"
      "<origin xyz='0 0 0.1'/><axis xyz='0 0 1'/><limit lower='-3' upper='3' effort='1' velocity='1'/></joint>"
      "<joint name='j2' type='revolute'><parent link='l1'/><child link='l2'/>"
      "<origin xyz='0 0 0.3'/><axis xyz='0 1 0'/><limit lower='-3' upper='3' effort='1' velocity='1'/></joint>"
      "<joint name='slide' type='prismatic'><parent link='l2'/><child link='l3'/>"
      "<origin xyz='0 0 0.05'/><axis xyz='1 0 0'/><limit lower='-0.02' upper='0.1' effort='1' velocity='1'/></joint>"
      "<joint name='fixed' type='fixed'><parent link='l2'/><child link='tip'/><origin xyz='0.2 0 0'/></joint>"
      "</robot>",
      "small.urdf");
  const std::vector<double> reach = small.reachBelow(small.movableJointIndex("j1"));
  EXPECT_DOUBLE_EQ(reach[small.linkIndex("base")], -1.0);
  EXPECT_DOUBLE_EQ(reach[small.linkIndex("l1")], 0.0);
  EXPECT_DOUBLE_EQ(reach[small.linkIndex("l2")], 0.3);
  EXPECT_DOUBLE_EQ(reach[small.linkIndex("tip")], 0.5);
  EXPECT_DOUBLE_EQ(reach[small.linkIndex("l3")], 0.3 + 0.05 + 0.1);
  int link = -1;
  Eigen::Vector3d axis;
  small.jointAxis(small.movableJointIndex("j2"), link, axis);
  EXPECT_EQ(link, small.linkIndex("l2"));
  EXPECT_TRUE(axis.isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_THROW(small.reachBelow(17), std::invalid_argument);

  const RobotModel model = nextageWithArms();
  Rng rng(5);
  std::vector<Eigen::Isometry3d> poses;
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::VectorXd q = model.jointPositions();
    for (const std::string& arm : model.armNames()) {
      const ArmChain& chain = model.arm(arm);
      for (int j = 0; j < chain.dof(); ++j) {
        q[model.movableJointIndex(chain.jointNames()[j])] = rng.uniform(chain.lower()[j], chain.upper()[j]);
      }
    }
    model.linkPoses(q, poses);
    for (int slot = 0; slot < static_cast<int>(model.movableJointNames().size()); ++slot) {
      if (model.joint(model.movableJointNames()[slot]).prismatic) continue;
      model.jointAxis(slot, link, axis);
      const Eigen::Vector3d point = poses[link].translation(), direction = poses[link].linear() * axis;
      const std::vector<double> bound = model.reachBelow(slot);
      for (size_t l = 0; l < bound.size(); ++l) {
        if (bound[l] < 0.0) continue;
        const double distance = direction.cross(poses[l].translation() - point).norm();
        EXPECT_LE(distance, bound[l] + 1e-12) << model.linkNames()[l];
      }
    }
  }
}
