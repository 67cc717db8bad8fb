#pragma once

#include <pinocchio/multibody.hpp>

#include <string>
#include <vector>

namespace planner_bridge {

/// The numeric plant x' = [v; aba(q, v, B u - k (q - q_rest) - d v - f_c tanh(s v))].
class NumericPlant {
 public:
  NumericPlant(const std::string& urdf_xml, const std::vector<double>& gravity,
               const std::vector<double>& armature, const std::vector<double>& stiffness,
               const std::vector<double>& rest, const std::vector<double>& damping,
               const std::vector<double>& friction, const std::vector<double>& sharpness,
               const std::vector<double>& B, int nu, const std::vector<std::string>& locked_joints,
               const std::vector<double>& reference_q);

  Eigen::VectorXd xdot(const Eigen::VectorXd& x, const Eigen::VectorXd& u);
  /// x' with an extra joint torque tau_extra (nv) added to B u.
  Eigen::VectorXd xdot_extra(const Eigen::VectorXd& x, const Eigen::VectorXd& u, const Eigen::VectorXd& tau_extra);
  double energy(const Eigen::VectorXd& x);

  /// One RK4 step of length dt with u and an extra joint torque tau_extra (nv) held constant.
  Eigen::VectorXd step(const Eigen::VectorXd& x, const Eigen::VectorXd& u, const Eigen::VectorXd& tau_extra,
                       double dt);

  /// step() into out (not aliasing x), without allocating; afterwards rate() is x' at x.
  void step_into(const Eigen::VectorXd& x, const Eigen::VectorXd& u, const Eigen::VectorXd& tau_extra, double dt,
                 Eigen::VectorXd& out);
  /// x' at the x of the last step_into (its first RK4 stage).
  const Eigen::VectorXd& rate() const { return k1_; }

  /// Replace every body's inertia by Inertia::FromDynamicParameters of its 10 parameters.
  void set_inertial_parameters(const Eigen::VectorXd& theta);

  /// Replace the rotor inertias added to the mass matrix's diagonal (per velocity coordinate).
  void set_armature(const Eigen::VectorXd& armature);

  /// Replace the passive-force parameters (per velocity coordinate).
  void set_passive(const Eigen::VectorXd& stiffness, const Eigen::VectorXd& rest, const Eigen::VectorXd& damping,
                   const Eigen::VectorXd& friction, const Eigen::VectorXd& sharpness);

  /// RK4 with u = u0 - K x evaluated in every stage. stop: 0 never, 1 on entering the box
  /// |x - center| < tolerance (angles modulo 2 pi), 2 the same for the angles only, 3 when the
  /// energy drops to energy_threshold. Returns the states (rows), the initial one included.
  Eigen::MatrixXd rollout(const Eigen::VectorXd& x0, const Eigen::MatrixXd& K, const Eigen::VectorXd& u0,
                          double dt, long steps, int stop, const Eigen::VectorXd& center,
                          const Eigen::VectorXd& tolerance, double energy_threshold);

 private:
  bool inside(const Eigen::VectorXd& x, const Eigen::VectorXd& center, const Eigen::VectorXd& tolerance,
              bool angles_only) const;

  void xdot_into(const Eigen::VectorXd& x, const Eigen::VectorXd& u, const Eigen::VectorXd& tau_extra,
                 Eigen::VectorXd& out);

  pinocchio::Model model_;
  pinocchio::Data data_;
  Eigen::VectorXd k_, rest_, d_, fc_, s_;
  Eigen::MatrixXd B_;
  int nu_ = 0;
  Eigen::VectorXd bu_, tau_, k1_, k2_, k3_, k4_, stage_;  // work vectors of xdot_into / step_into
};

}  // namespace planner_bridge
