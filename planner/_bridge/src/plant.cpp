// A numeric Pinocchio plant (double, pinocchio::aba) with fixed-step RK4 rollouts under a
// linear state feedback u = u0 - K x, stopped early when the state enters a target set. Used
// by the rewinding search, whose falls must be simulated thousands of seconds in total.
#include "plant.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/energy.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <cmath>
#include <stdexcept>

namespace planner_bridge {

namespace {
// Arguments as Eigen::Ref<const VectorXd>: the signature of Pinocchio's explicit instantiations
// for double (PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION, compiled in libpinocchio_default), so this
// file links them instead of instantiating the algorithms again (a VectorXd or a segment would
// instantiate them anew: about 100 s more of compile time).
using ConstRef = Eigen::Ref<const Eigen::VectorXd>;

// RK4 of x' = f(x) over dt for the rollouts under a feedback evaluated in every stage (the
// same stages as NumericPlant::step_into).
template <typename F>
Eigen::VectorXd rk4_step(const F& f, const Eigen::VectorXd& x, double dt) {
  const Eigen::VectorXd k1 = f(x);
  const Eigen::VectorXd k2 = f(x + 0.5 * dt * k1);
  const Eigen::VectorXd k3 = f(x + 0.5 * dt * k2);
  const Eigen::VectorXd k4 = f(x + dt * k3);
  return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}
}  // namespace

NumericPlant::NumericPlant(const std::string& urdf_xml, const std::vector<double>& gravity,
                           const std::vector<double>& armature, const std::vector<double>& stiffness,
                           const std::vector<double>& rest, const std::vector<double>& damping,
                           const std::vector<double>& friction, const std::vector<double>& sharpness,
                           const std::vector<double>& B, int nu,
                           const std::vector<std::string>& locked_joints,
                           const std::vector<double>& reference_q) {
  pinocchio::Model full;
  pinocchio::urdf::buildModelFromXML(urdf_xml, full);
  model_ = full;
  if (!locked_joints.empty()) {
    std::vector<pinocchio::JointIndex> ids;
    for (const auto& name : locked_joints) {
      if (!full.existJointName(name)) throw std::invalid_argument("unknown joint to lock: " + name);
      ids.push_back(full.getJointId(name));
    }
    const Eigen::VectorXd q_ref = Eigen::Map<const Eigen::VectorXd>(reference_q.data(), full.nq);
    model_ = pinocchio::buildReducedModel(full, ids, q_ref);  // the instantiation for VectorXd
  }
  const auto nv = static_cast<size_t>(model_.nv);
  if (model_.nq != model_.nv) throw std::invalid_argument("the numeric plant needs nq == nv");
  for (const auto* v : {&armature, &stiffness, &rest, &damping, &friction, &sharpness})
    if (v->size() != nv) throw std::invalid_argument("joint parameter vectors must have nv entries");
  if (gravity.size() != 3) throw std::invalid_argument("gravity: expected 3 values");
  if (B.size() != nv * static_cast<size_t>(nu)) throw std::invalid_argument("B: expected nv x nu values");
  model_.gravity.linear(Eigen::Vector3d(gravity[0], gravity[1], gravity[2]));
  auto vec = [](const std::vector<double>& v) { return Eigen::Map<const Eigen::VectorXd>(v.data(), v.size()); };
  model_.armature = vec(armature);
  k_ = vec(stiffness);
  rest_ = vec(rest);
  d_ = vec(damping);
  fc_ = vec(friction);
  s_ = vec(sharpness);
  B_ = Eigen::Map<const Eigen::MatrixXd>(B.data(), model_.nv, nu);  // column-major nv x nu
  data_ = pinocchio::Data(model_);
  nu_ = nu;
}

Eigen::VectorXd NumericPlant::xdot(const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
  return xdot_extra(x, u, Eigen::VectorXd::Zero(model_.nv));
}

Eigen::VectorXd NumericPlant::xdot_extra(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                         const Eigen::VectorXd& tau_extra) {
  const Eigen::Index n = model_.nv;
  if (x.size() != 2 * n || u.size() != nu_ || tau_extra.size() != n)
    throw std::invalid_argument("xdot: x (2 nv), u (nu) or tau_extra (nv) has the wrong size");
  Eigen::VectorXd out(2 * n);
  xdot_into(x, u, tau_extra, out);
  return out;
}

// The one evaluation of x' (sizes checked by the callers); out must not alias x.
void NumericPlant::xdot_into(const Eigen::VectorXd& x, const Eigen::VectorXd& u, const Eigen::VectorXd& tau_extra,
                             Eigen::VectorXd& out) {
  const Eigen::Index n = model_.nv;
  const auto q = x.head(n), v = x.tail(n);
  bu_.noalias() = B_ * u;
  tau_ = bu_ + tau_extra - k_.cwiseProduct(q - rest_) - d_.cwiseProduct(v);
  for (Eigen::Index i = 0; i < n; ++i) tau_[i] -= fc_[i] * std::tanh(s_[i] * v[i]);
  out.resize(2 * n);
  out.head(n) = v;
  out.tail(n) = pinocchio::aba(model_, data_, ConstRef(q), ConstRef(v), ConstRef(tau_));
}

// One classical RK4 step of x' = f(x) over dt (the only RK4 of the numeric plant), in the
// plant's work vectors; k1 = f(x) stays in k1_.
void NumericPlant::step_into(const Eigen::VectorXd& x, const Eigen::VectorXd& u, const Eigen::VectorXd& tau_extra,
                             double dt, Eigen::VectorXd& out) {
  xdot_into(x, u, tau_extra, k1_);
  stage_ = x + 0.5 * dt * k1_;
  xdot_into(stage_, u, tau_extra, k2_);
  stage_ = x + 0.5 * dt * k2_;
  xdot_into(stage_, u, tau_extra, k3_);
  stage_ = x + dt * k3_;
  xdot_into(stage_, u, tau_extra, k4_);
  out = x + (dt / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
}

Eigen::VectorXd NumericPlant::step(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                   const Eigen::VectorXd& tau_extra, double dt) {
  const Eigen::Index n = model_.nv;
  if (x.size() != 2 * n || u.size() != nu_ || tau_extra.size() != n)
    throw std::invalid_argument("step: x (2 nv), u (nu) or tau_extra (nv) has the wrong size");
  Eigen::VectorXd out(2 * n);
  step_into(x, u, tau_extra, dt, out);
  return out;
}

void NumericPlant::set_inertial_parameters(const Eigen::VectorXd& theta) {
  const Eigen::Index bodies = static_cast<Eigen::Index>(model_.njoints) - 1;
  if (theta.size() != 10 * bodies) throw std::invalid_argument("theta: expected 10 values per body");
  for (Eigen::Index b = 0; b < bodies; ++b) {
    const Eigen::Matrix<double, 10, 1> p = theta.segment<10>(10 * b);
    auto& inertia = model_.inertias[static_cast<pinocchio::JointIndex>(b + 1)];
    if (p.isZero(0.0)) {  // a massless body (a free-floating base's carriage): no inertia at all
      inertia = pinocchio::Inertia::Zero();
      continue;
    }
    if (!(p[0] > 0)) throw std::invalid_argument("theta: every body mass must be positive (or the body all zero)");
    inertia = pinocchio::Inertia::FromDynamicParameters(p);
  }
}

void NumericPlant::set_armature(const Eigen::VectorXd& armature) {
  if (armature.size() != model_.nv) throw std::invalid_argument("armature must have nv entries");
  if ((armature.array() < 0).any()) throw std::invalid_argument("armature must be >= 0");
  model_.armature = armature;
}

void NumericPlant::set_passive(const Eigen::VectorXd& stiffness, const Eigen::VectorXd& rest,
                               const Eigen::VectorXd& damping, const Eigen::VectorXd& friction,
                               const Eigen::VectorXd& sharpness) {
  const Eigen::Index n = model_.nv;
  for (const auto* v : {&stiffness, &rest, &damping, &friction, &sharpness})
    if (v->size() != n) throw std::invalid_argument("passive parameters must have nv entries");
  k_ = stiffness;
  rest_ = rest;
  d_ = damping;
  fc_ = friction;
  s_ = sharpness;
}

double NumericPlant::energy(const Eigen::VectorXd& x) {
  const Eigen::Index n = model_.nv;
  const Eigen::VectorXd q = x.head(n), v = x.tail(n);
  const double spring = 0.5 * (k_.array() * (q - rest_).array().square()).sum();
  return pinocchio::computeKineticEnergy(model_, data_, ConstRef(q), ConstRef(v)) +
         pinocchio::computePotentialEnergy(model_, data_, ConstRef(q)) + spring;
}

bool NumericPlant::inside(const Eigen::VectorXd& x, const Eigen::VectorXd& center,
                          const Eigen::VectorXd& tolerance, bool angles_only) const {
  const Eigen::Index n = model_.nv;
  for (Eigen::Index i = 0; i < (angles_only ? n : 2 * n); ++i) {
    double e = x[i] - center[i];
    if (i < n) e = std::remainder(e, 2 * M_PI);  // angles modulo 2 pi
    if (!(std::abs(e) < tolerance[i])) return false;
  }
  return true;
}

Eigen::MatrixXd NumericPlant::rollout(const Eigen::VectorXd& x0, const Eigen::MatrixXd& K,
                                      const Eigen::VectorXd& u0, double dt, long steps, int stop,
                                      const Eigen::VectorXd& center, const Eigen::VectorXd& tolerance,
                                      double energy_threshold) {
  const Eigen::Index nx = 2 * model_.nv;
  if (x0.size() != nx || K.rows() != nu_ || K.cols() != nx || u0.size() != nu_)
    throw std::invalid_argument("rollout: x0 (nx), K (nu x nx) or u0 (nu) has the wrong size");
  std::vector<Eigen::VectorXd> xs{x0};
  Eigen::VectorXd x = x0;
  auto f = [&](const Eigen::VectorXd& z) { return xdot(z, u0 - K * z); };
  for (long k = 0; k < steps; ++k) {
    x = rk4_step(f, x, dt);
    xs.push_back(x);
    if (!x.allFinite()) break;
    if ((stop == 1 && inside(x, center, tolerance, false)) || (stop == 2 && inside(x, center, tolerance, true)) ||
        (stop == 3 && energy(x) <= energy_threshold))
      break;
  }
  Eigen::MatrixXd out(static_cast<Eigen::Index>(xs.size()), nx);
  for (size_t i = 0; i < xs.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = xs[i].transpose();
  return out;
}

}  // namespace planner_bridge
