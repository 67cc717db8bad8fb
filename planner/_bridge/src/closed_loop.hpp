#pragma once

#include "plant.hpp"

#include <Eigen/Core>

#include <functional>
#include <vector>

namespace planner_bridge {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// What a closed loop of linear feedback needs, sampled once on the control grid (n_c samples)
/// and the plant grid. The random numbers are drawn by the caller (planner/sim/compiled.py).
struct LoopInputs {
  Eigen::VectorXd x0;
  double t0 = 0, dt = 1e-3, max_state = 1e4;
  long steps = 0;
  int every = 1, delay = 0;
  RowMatrix u_ff;        ///< n_c x nu feedforward [N m]
  RowMatrix x_ref;       ///< n_c x nx reference state
  RowMatrix K;           ///< n_c x (nu nx), each row a row-major nu x nx gain
  Eigen::VectorXd wrap;  ///< n_c flags: wrap the angle errors into [-pi, pi)
  Eigen::VectorXd angular;  ///< nx flags: the state entries that are angles (revolute joints)
  Eigen::VectorXd limits;   ///< nu saturation limits [N m]
  Eigen::VectorXd noise_amp;  ///< nx noise amplitudes (empty: no measurement noise)
  RowMatrix noise_draw;     ///< n_c x nx standard draws
  RowMatrix tau_noise;      ///< n_c x nv joint torque noise held over each control period (empty: none)
  RowMatrix impulse_window; ///< m x 2: [t_start, t_end) [s]
  RowMatrix impulse_torque; ///< m x nv [N m]
};

/// The outcome: rows up to the end or the first state that left |x| <= max_state.
struct LoopRun {
  Eigen::VectorXd t;       ///< plant times, t0 included
  RowMatrix x;             ///< true states
  RowMatrix applied;       ///< torques applied over each step (the last one repeated)
  RowMatrix acceleration;  ///< ddq at (x, applied) without the extra torques
  RowMatrix measured;      ///< states the controller saw
  RowMatrix commanded;     ///< controller outputs before delay and saturation
  long samples = 0;        ///< control samples taken
  bool diverged = false;
};

/// A controller's law at control sample j (time t [s]): the command (nu) from the measured state.
using ControlLaw =
    std::function<void(long j, double t, const Eigen::VectorXd& measured, Eigen::VectorXd& command)>;

/// The closed loop of planner.sim.simulate (RK4 plant, zero-order hold, saturation, delay,
/// measurement and torque noise, impulses), stepped in C++, with `law` called once per control
/// sample (the schedule fields of `in` are not read).
LoopRun run_loop(NumericPlant& plant, const LoopInputs& in, const ControlLaw& law);

/// run_loop with u = u_ff - K e, the schedule of `in`.
LoopRun run_linear_feedback_loop(NumericPlant& plant, const LoopInputs& in);

/// The loop over many cases, case i on plants[i] (distinct plants: each holds its own Pinocchio
/// data), spread over `workers` threads; the runs in the cases' order.
std::vector<LoopRun> run_linear_feedback_batch(const std::vector<NumericPlant*>& plants,
                                               const std::vector<const LoopInputs*>& cases, int workers);

}  // namespace planner_bridge
