// The closed loop of planner/sim/simulate.py for a schedule of linear feedback, in C++: the same
// operations in the same order (so that the two loops agree to rounding), none of the Python.
#include "closed_loop.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <set>
#include <thread>
#include <cmath>
#include <stdexcept>
#include <string>

namespace planner_bridge {

namespace {

// numpy's (a + pi) % (2 pi) - pi: the floor modulo of planner.angles.wrap.
double wrap_angle(double a) {
  const double period = 2 * M_PI;
  double m = std::fmod(a + M_PI, period);
  if (m != 0) {
    if (m < 0) m += period;
  } else {
    m = 0.0;
  }
  return m - M_PI;
}

void check(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("closed loop: " + what);
}

}  // namespace

LoopRun run_loop(NumericPlant& plant, const LoopInputs& in, const ControlLaw& law) {
  const Eigen::Index nx = in.x0.size(), nv = nx / 2, nu = in.limits.size();
  check(in.every >= 1 && in.delay >= 0 && in.steps >= 0, "every >= 1, delay >= 0 and steps >= 0");
  const Eigen::Index n_c = (in.steps + in.every - 1) / in.every;  // control samples of the run
  const bool noisy = in.noise_amp.size() > 0;
  check(!noisy || (in.noise_amp.size() == nx && in.noise_draw.rows() >= n_c && in.noise_draw.cols() == nx),
        "measurement noise: amplitudes nx, draws n x nx");
  const bool torque_noise = in.tau_noise.size() > 0;
  check(!torque_noise || (in.tau_noise.rows() >= n_c && in.tau_noise.cols() == nv), "torque noise: n x nv");
  const Eigen::Index m = in.impulse_window.rows();
  check(in.impulse_torque.rows() == m && (m == 0 || (in.impulse_window.cols() == 2 && in.impulse_torque.cols() == nv)),
        "impulses: windows m x 2, torques m x nv");

  LoopRun run;
  run.t.resize(in.steps + 1);
  run.x.resize(in.steps + 1, nx);
  run.applied.resize(in.steps + 1, nu);
  run.measured.resize(n_c, nx);
  run.commanded.resize(n_c, nu);
  Eigen::VectorXd x = in.x0, u = Eigen::VectorXd::Zero(nu), tau_noise = Eigen::VectorXd::Zero(nv);
  Eigen::VectorXd measured(nx), command(nu), tau_extra(nv), x_next(nx);
  run.acceleration.resize(in.steps + 1, nv);
  run.t[0] = in.t0;
  run.x.row(0) = x.transpose();
  long k = 0, rows = 1, j = 0;
  for (; k < in.steps; ++k) {
    const double t = in.t0 + static_cast<double>(k) * in.dt;
    if (k % in.every == 0) {
      measured = x;
      if (noisy) measured = measured + (in.noise_amp.array() * in.noise_draw.row(j).transpose().array()).matrix();
      law(j, t, measured, command);
      check(command.size() == nu, "the controller returned " + std::to_string(command.size()) +
                                      " values, expected " + std::to_string(nu));
      run.measured.row(j) = measured.transpose();
      run.commanded.row(j) = command.transpose();
      if (j >= in.delay)
        u = run.commanded.row(j - in.delay).transpose();
      else
        u.setZero();
      for (Eigen::Index i = 0; i < nu; ++i) u[i] = std::min(std::max(u[i], -in.limits[i]), in.limits[i]);
      if (torque_noise) tau_noise = in.tau_noise.row(j).transpose();
      ++j;
    }
    tau_extra = tau_noise;
    for (Eigen::Index i = 0; i < m; ++i)
      if (in.impulse_window(i, 0) <= t && t < in.impulse_window(i, 1))
        tau_extra = tau_extra + in.impulse_torque.row(i).transpose();
    plant.step_into(x, u, tau_extra, in.dt, x_next);
    // the trajectory's ddq at (x, u) without extra torques: the step's first stage where none act
    if ((tau_extra.array() == 0).all())
      run.acceleration.row(k) = plant.rate().tail(nv).transpose();
    else
      run.acceleration.row(k) = plant.xdot(x, u).tail(nv).transpose();
    x.swap(x_next);
    run.applied.row(k) = u.transpose();
    run.t[k + 1] = t + in.dt;
    run.x.row(k + 1) = x.transpose();
    ++rows;
    if (x.hasNaN() || !(x.cwiseAbs().maxCoeff() <= in.max_state)) {  // numpy: NaN fails the test
      run.diverged = true;
      break;
    }
  }
  run.applied.row(rows - 1) = u.transpose();
  run.samples = j;
  run.t.conservativeResize(rows);
  run.x.conservativeResize(rows, nx);
  run.applied.conservativeResize(rows, nu);
  run.measured.conservativeResize(j, nx);
  run.commanded.conservativeResize(j, nu);
  run.acceleration.row(rows - 1) = plant.xdot(x, u).tail(nv).transpose();
  run.acceleration.conservativeResize(rows, nv);
  return run;
}

LoopRun run_linear_feedback_loop(NumericPlant& plant, const LoopInputs& in) {
  const Eigen::Index nx = in.x0.size(), nu = in.limits.size();
  const Eigen::Index n_c = in.u_ff.rows();
  check(in.every >= 1 && in.steps >= 0, "every >= 1 and steps >= 0");
  check(n_c >= (in.steps + in.every - 1) / in.every, "the schedule has fewer samples than the run");
  check(in.u_ff.cols() == nu && in.x_ref.rows() == n_c && in.x_ref.cols() == nx && in.K.rows() == n_c &&
            in.K.cols() == nu * nx && in.wrap.size() == n_c && in.angular.size() == nx,
        "schedule shapes: u_ff n x nu, x_ref n x nx, K n x (nu nx), wrap n, angular nx");
  Eigen::VectorXd e(nx);
  return run_loop(plant, in, [&](long j, double, const Eigen::VectorXd& measured, Eigen::VectorXd& command) {
    e = measured - in.x_ref.row(j).transpose();
    if (in.wrap[j] != 0)
      for (Eigen::Index i = 0; i < nx; ++i)
        if (in.angular[i] != 0) e[i] = wrap_angle(e[i]);
    // u = u_ff - K e with each row's dot product summed left to right, as numpy's K @ e does
    // for these sizes (Eigen's vectorized product would differ in the last bits)
    const double* K = in.K.row(j).data();
    command.resize(nu);
    for (Eigen::Index i = 0; i < nu; ++i) {
      double dot = 0.0;
      for (Eigen::Index c = 0; c < nx; ++c) dot += K[i * nx + c] * e[c];
      command[i] = in.u_ff(j, i) - dot;
    }
  });
}

std::vector<LoopRun> run_linear_feedback_batch(const std::vector<NumericPlant*>& plants,
                                               const std::vector<const LoopInputs*>& cases, int workers) {
  check(plants.size() == cases.size(), "batch: one plant per case");
  check(std::set<NumericPlant*>(plants.begin(), plants.end()).size() == plants.size(),
        "batch: every case needs its own plant");
  std::vector<LoopRun> runs(cases.size());
  std::vector<std::exception_ptr> errors(cases.size());
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i = next++; i < cases.size(); i = next++) {
      try {
        runs[i] = run_linear_feedback_loop(*plants[i], *cases[i]);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  const int n = std::max(1, std::min<int>(workers, static_cast<int>(cases.size())));
  std::vector<std::thread> threads;
  for (int w = 1; w < n; ++w) threads.emplace_back(work);
  work();
  for (auto& t : threads) t.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  return runs;
}

}  // namespace planner_bridge
