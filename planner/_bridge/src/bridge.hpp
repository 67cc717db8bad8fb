// Pinocchio's rigid-body algorithms instantiated on casadi::SX.
//
// Each `build_*` function takes a model whose scalar is casadi::SX (its inertias may be
// symbolic) and symbolic inputs, runs one family of Pinocchio algorithms, and returns the
// resulting expressions. The families live in separate translation units so that the
// template-heavy instantiations compile in parallel.
#pragma once

// The CasADi support header must come before any other Pinocchio header.
#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/multibody.hpp>

#include <map>
#include <string>

namespace planner_bridge {

using SX = casadi::SX;

// The joint types by their names in JointCollectionDefaultTpl, once for models and data
// (K is JointModel or JointData).
#define PLANNER_URDF_JOINTS(K)                                                                   \
  typename Default::K##RX, typename Default::K##RY, typename Default::K##RZ,                   \
      typename Default::K##FreeFlyer, typename Default::K##Planar,                             \
      typename Default::K##RevoluteUnaligned, typename Default::K##PX, typename Default::K##PY, \
      typename Default::K##PZ, typename Default::K##PrismaticUnaligned,                        \
      typename Default::K##RUBX, typename Default::K##RUBY, typename Default::K##RUBZ,          \
      typename Default::K##RevoluteUnboundedUnaligned

/// The joint types a URDF can produce (Pinocchio's parser maps revolute, continuous, prismatic,
/// floating and planar joints onto these; fixed joints become frames). Pinocchio's default
/// collection also holds spherical, helical, universal, ellipsoid, translation, composite and
/// mimic joints, and every algorithm is instantiated for every type of its model's collection:
/// on casadi::SX that was most of the bridge's compile time. The arithmetic of each joint type
/// is the same class in both collections, so the expressions are the same.
template <typename S, int O>
struct UrdfJointCollectionTpl {
  typedef S Scalar;
  static constexpr int Options = O;
  typedef pinocchio::JointCollectionDefaultTpl<S, O> Default;
  typedef boost::variant<PLANNER_URDF_JOINTS(JointModel)> JointModelVariant;
  typedef boost::variant<PLANNER_URDF_JOINTS(JointData)> JointDataVariant;
};

#undef PLANNER_URDF_JOINTS

using ModelSX = pinocchio::ModelTpl<SX, 0, UrdfJointCollectionTpl>;
using DataSX = pinocchio::DataTpl<SX, 0, UrdfJointCollectionTpl>;
using VectorSX = Eigen::Matrix<SX, Eigen::Dynamic, 1>;
using MatrixSX = Eigen::Matrix<SX, Eigen::Dynamic, Eigen::Dynamic>;

/// Symbolic inputs shared by every function of one model.
struct Inputs {
  SX q;    // configuration, nq
  SX v;    // velocity, nv
  SX a;    // acceleration, nv
  SX tau;  // joint torque, nv
};

/// Output expressions by name (for example "ddq", "M", "p").
using Outputs = std::map<std::string, SX>;

SX to_sx(const MatrixSX& m);
VectorSX to_eigen(const SX& v);

/// ABA: ddq(q, v, tau).
void build_forward_dynamics(const ModelSX& model, const Inputs& in, Outputs& out);
/// RNEA: tau(q, v, a); nonlinear effects h(q, v); generalized gravity g(q).
void build_inverse_dynamics(const ModelSX& model, const Inputs& in, Outputs& out);
/// CRBA: symmetric M(q); kinetic energy T(q, v); potential energy V(q).
void build_mass_and_energy(const ModelSX& model, const Inputs& in, Outputs& out);
/// Center of mass c(q); placements and world-aligned Jacobians of every frame.
void build_kinematics(const ModelSX& model, const Inputs& in, Outputs& out);

}  // namespace planner_bridge
