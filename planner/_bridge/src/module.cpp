// Python entry point of the bridge: URDF text in, serialized casadi.Function objects out.
#include "bridge.hpp"
#include "closed_loop.hpp"
#include "plant.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <casadi/config.h>

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/map.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

namespace nb = nanobind;
using namespace planner_bridge;

namespace {

using FunctionMap = std::map<std::string, std::string>;

// Runs every algorithm family on `model` and serializes one casadi.Function per quantity.
// With a non-empty `theta`, the functions take it as their last input.
FunctionMap make_functions(const ModelSX& model, const SX& theta) {
  Inputs in{SX::sym("q", model.nq), SX::sym("v", model.nv), SX::sym("a", model.nv),
            SX::sym("tau", model.nv)};
  Outputs out;
  build_forward_dynamics(model, in, out);
  build_inverse_dynamics(model, in, out);
  build_mass_and_energy(model, in, out);
  build_kinematics(model, in, out);

  const bool parametric = !theta.is_empty();
  FunctionMap result;
  auto add = [&](const std::string& name, std::vector<SX> args, std::vector<std::string> arg_names,
                 const std::vector<std::string>& outs) {
    if (parametric) {
      args.push_back(theta);
      arg_names.push_back("theta");
    }
    std::vector<SX> res;
    for (const auto& o : outs) res.push_back(out.at(o));
    result[name] = casadi::Function(name, args, res, arg_names, outs).serialize();
  };
  add("forward_dynamics", {in.q, in.v, in.tau}, {"q", "v", "tau"}, {"ddq"});
  add("inverse_dynamics", {in.q, in.v, in.a}, {"q", "v", "a"}, {"tau"});
  add("mass_matrix", {in.q}, {"q"}, {"M"});
  add("nonlinear_effects", {in.q, in.v}, {"q", "v"}, {"h"});
  add("gravity", {in.q}, {"q"}, {"g"});
  add("kinetic_energy", {in.q, in.v}, {"q", "v"}, {"T"});
  add("potential_energy", {in.q}, {"q"}, {"V"});
  add("com", {in.q}, {"q"}, {"com"});
  add("frame_placement", {in.q}, {"q"}, {"p", "R"});
  add("frame_jacobian", {in.q}, {"q"}, {"J"});
  return result;
}

pinocchio::Model build_model(const std::string& urdf_xml, const std::vector<double>& gravity,
                             const std::vector<std::string>& locked_joints,
                             const std::vector<double>& reference_q,
                             const std::vector<double>& armature) {
  pinocchio::Model full;
  pinocchio::urdf::buildModelFromXML(urdf_xml, full);
  if (gravity.size() != 3) throw std::invalid_argument("gravity: expected 3 values");

  pinocchio::Model model = full;
  if (!locked_joints.empty()) {
    if (reference_q.size() != static_cast<size_t>(full.nq))
      throw std::invalid_argument("reference configuration: expected " + std::to_string(full.nq) +
                                  " values, got " + std::to_string(reference_q.size()));
    std::vector<pinocchio::JointIndex> ids;
    for (const auto& name : locked_joints) {
      if (!full.existJointName(name)) throw std::invalid_argument("unknown joint to lock: " + name);
      ids.push_back(full.getJointId(name));
    }
    Eigen::VectorXd q0 = Eigen::Map<const Eigen::VectorXd>(reference_q.data(), full.nq);
    model = pinocchio::buildReducedModel(full, ids, q0);
  }
  model.gravity.linear(Eigen::Vector3d(gravity[0], gravity[1], gravity[2]));
  if (armature.size() != static_cast<size_t>(model.nv))
    throw std::invalid_argument("armature: expected " + std::to_string(model.nv) +
                                " values, got " + std::to_string(armature.size()));
  model.armature = Eigen::Map<const Eigen::VectorXd>(armature.data(), model.nv);
  return model;
}

nb::dict generate(const std::string& urdf_xml, const std::vector<double>& gravity,
                  const std::vector<double>& armature,
                  const std::vector<std::string>& locked_joints,
                  const std::vector<double>& reference_q) {
  pinocchio::Model model;
  try {
    model = build_model(urdf_xml, gravity, locked_joints, reference_q, armature);
  } catch (const std::exception& e) {
    throw nb::value_error(e.what());
  }
  pinocchio::ModelTpl<double, 0, UrdfJointCollectionTpl> urdf_model;
  try {
    urdf_model = model;  // Pinocchio's copy across joint collections
  } catch (const std::invalid_argument& e) {
    throw nb::value_error(e.what());  // a joint type no URDF yields: "<type> not contained in ..."
  }
  const ModelSX model_sx = urdf_model.cast<SX>();

  // The 10 standard inertial parameters of every body (Inertia::toDynamicParameters order:
  // m, m c, then the rotational inertia about the joint frame origin: xx, xy, yy, xz, yz, zz).
  const Eigen::Index nbodies = static_cast<Eigen::Index>(model.njoints) - 1;
  SX theta = SX::sym("theta", 10 * nbodies);
  ModelSX model_theta = model_sx;
  std::vector<double> theta_nominal;
  for (Eigen::Index b = 0; b < nbodies; ++b) {
    const auto j = static_cast<pinocchio::JointIndex>(b + 1);
    const VectorSX params = to_eigen(theta(casadi::Slice(static_cast<casadi_int>(10 * b), static_cast<casadi_int>(10 * (b + 1)))));
    model_theta.inertias[j] = pinocchio::InertiaTpl<SX>::FromDynamicParameters(params);
    const Eigen::Matrix<double, 10, 1> p = model.inertias[j].toDynamicParameters();
    theta_nominal.insert(theta_nominal.end(), p.data(), p.data() + 10);
  }

  nb::dict result;
  result["functions"] = make_functions(model_sx, SX());
  result["parametric"] = make_functions(model_theta, theta);
  result["theta"] = theta_nominal;
  result["nq"] = model.nq;
  result["nv"] = model.nv;
  std::vector<std::string> joint_names(model.names.begin() + 1, model.names.end());
  result["joint_names"] = joint_names;
  std::vector<std::string> frame_names;
  for (const auto& f : model.frames) frame_names.push_back(f.name);
  result["frame_names"] = frame_names;
  return result;
}

// Benchmark aid: seconds per call of Pinocchio's numeric C++ ABA (double) on `n_states`
// random states, each evaluated `repeat` times; the Python binding's overhead is excluded.
double aba_seconds_per_call(const std::string& urdf_xml, int n_states, int repeat) {
  pinocchio::Model model;
  pinocchio::urdf::buildModelFromXML(urdf_xml, model);
  pinocchio::Data data(model);
  Eigen::VectorXd lo = model.lowerPositionLimit, hi = model.upperPositionLimit;
  for (Eigen::Index i = 0; i < lo.size(); ++i)
    if (!(hi[i] - lo[i] > 0) || hi[i] - lo[i] > 6.3) lo[i] = -3.14, hi[i] = 3.14;
  std::vector<Eigen::VectorXd> qs, vs, taus;
  for (int k = 0; k < n_states; ++k) {
    qs.push_back(pinocchio::randomConfiguration(model, lo, hi));
    vs.push_back(Eigen::VectorXd::Random(model.nv));
    taus.push_back(Eigen::VectorXd::Random(model.nv));
  }
  double sink = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < repeat; ++r)
    for (int k = 0; k < n_states; ++k) {
      // Eigen::Ref arguments: Pinocchio's explicit instantiation for double is linked, not
      // instantiated again here (see plant.cpp), and it is the ABA the numeric plant runs.
      using ConstRef = Eigen::Ref<const Eigen::VectorXd>;
      sink += pinocchio::aba(model, data, ConstRef(qs[k]), ConstRef(vs[k]), ConstRef(taus[k]))[0];
    }
  const auto t1 = std::chrono::steady_clock::now();
  if (sink == 0.123456789) throw std::runtime_error("unlikely");  // keep the loop alive
  return std::chrono::duration<double>(t1 - t0).count() / (double(n_states) * repeat);
}

}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "Pinocchio's algorithms on casadi::SX, returned as serialized casadi.Function objects.";
  m.def("generate", &generate, nb::arg("urdf_xml"), nb::arg("gravity"), nb::arg("armature"),
        nb::arg("locked_joints"), nb::arg("reference_q"),
        "Build the model from URDF text (optionally with joints locked at reference_q) and return "
        "its dynamics as serialized casadi.Function objects, nominal and inertia-parametric.");
  m.def("aba_seconds_per_call", &aba_seconds_per_call, nb::arg("urdf_xml"), nb::arg("n_states"),
        nb::arg("repeat"), "Benchmark aid: seconds per call of Pinocchio's C++ ABA on random states.");
  nb::class_<NumericPlant>(m, "NumericPlant",
                            "Numeric Pinocchio plant with fast RK4 rollouts under linear state feedback.")
      .def(nb::init<const std::string&, const std::vector<double>&, const std::vector<double>&,
                    const std::vector<double>&, const std::vector<double>&, const std::vector<double>&,
                    const std::vector<double>&, const std::vector<double>&, const std::vector<double>&, int,
                    const std::vector<std::string>&, const std::vector<double>&>(),
           nb::arg("urdf_xml"), nb::arg("gravity"), nb::arg("armature"), nb::arg("stiffness"), nb::arg("rest"),
           nb::arg("damping"), nb::arg("friction"), nb::arg("sharpness"), nb::arg("B"), nb::arg("nu"),
           nb::arg("locked_joints"), nb::arg("reference_q"))
      .def("xdot", &NumericPlant::xdot, nb::arg("x"), nb::arg("u"))
      .def("xdot_extra", &NumericPlant::xdot_extra, nb::arg("x"), nb::arg("u"), nb::arg("tau_extra"))
      .def("energy", &NumericPlant::energy, nb::arg("x"))
      .def("step", &NumericPlant::step, nb::arg("x"), nb::arg("u"), nb::arg("tau_extra"), nb::arg("dt"))
      .def("set_inertial_parameters", &NumericPlant::set_inertial_parameters, nb::arg("theta"))
      .def("set_armature", &NumericPlant::set_armature, nb::arg("armature"))
      .def("set_passive", &NumericPlant::set_passive, nb::arg("stiffness"), nb::arg("rest"), nb::arg("damping"),
           nb::arg("friction"), nb::arg("sharpness"))
      .def("rollout", &NumericPlant::rollout, nb::arg("x0"), nb::arg("K"), nb::arg("u0"), nb::arg("dt"),
           nb::arg("steps"), nb::arg("stop"), nb::arg("center"), nb::arg("tolerance"),
           nb::arg("energy_threshold"), nb::call_guard<nb::gil_scoped_release>());
  nb::class_<LoopInputs>(m, "LoopInputs", "A closed loop of linear feedback sampled on its grids (see closed_loop.hpp).")
      .def(nb::init<>())
      .def_rw("x0", &LoopInputs::x0)
      .def_rw("t0", &LoopInputs::t0)
      .def_rw("dt", &LoopInputs::dt)
      .def_rw("max_state", &LoopInputs::max_state)
      .def_rw("steps", &LoopInputs::steps)
      .def_rw("every", &LoopInputs::every)
      .def_rw("delay", &LoopInputs::delay)
      .def_rw("u_ff", &LoopInputs::u_ff)
      .def_rw("x_ref", &LoopInputs::x_ref)
      .def_rw("K", &LoopInputs::K)
      .def_rw("wrap", &LoopInputs::wrap)
      .def_rw("angular", &LoopInputs::angular)
      .def_rw("limits", &LoopInputs::limits)
      .def_rw("noise_amp", &LoopInputs::noise_amp)
      .def_rw("noise_draw", &LoopInputs::noise_draw)
      .def_rw("tau_noise", &LoopInputs::tau_noise)
      .def_rw("impulse_window", &LoopInputs::impulse_window)
      .def_rw("impulse_torque", &LoopInputs::impulse_torque);
  nb::class_<LoopRun>(m, "LoopRun", "The outcome of a compiled closed loop (see closed_loop.hpp).")
      .def_ro("t", &LoopRun::t)
      .def_ro("x", &LoopRun::x)
      .def_ro("applied", &LoopRun::applied)
      .def_ro("acceleration", &LoopRun::acceleration)
      .def_ro("measured", &LoopRun::measured)
      .def_ro("commanded", &LoopRun::commanded)
      .def_ro("samples", &LoopRun::samples)
      .def_ro("diverged", &LoopRun::diverged);
  m.def("run_linear_feedback_loop", &run_linear_feedback_loop, nb::arg("plant"), nb::arg("inputs"),
        nb::call_guard<nb::gil_scoped_release>(),
        "The closed loop of planner.sim.simulate under u = u_ff - K e, stepped in C++.");
  m.def(
      "run_sampled_loop",
      [](NumericPlant& plant, const LoopInputs& inputs, nb::callable law) {
        // the GIL stays held: the law is Python, called once per control sample; a Python
        // exception it raises leaves the loop as that exception
        return run_loop(plant, inputs,
                        [&](long, double t, const Eigen::VectorXd& measured, Eigen::VectorXd& command) {
                          command = nb::cast<Eigen::VectorXd>(law(t, measured));
                        });
      },
      nb::arg("plant"), nb::arg("inputs"), nb::arg("law"),
      "The closed loop of planner.sim.simulate stepped in C++, law(t, measured) -> command (nu) called "
      "once per control sample.");
  m.def(
      "run_linear_feedback_batch",
      [](const std::vector<NumericPlant*>& plants, const std::vector<const LoopInputs*>& cases, int workers) {
        return run_linear_feedback_batch(plants, cases, workers);
      },
      nb::arg("plants"), nb::arg("cases"), nb::arg("workers") = 1, nb::call_guard<nb::gil_scoped_release>(),
      "run_linear_feedback_loop over many cases in one call (one plant per case), on `workers` threads.");
  m.attr("pinocchio_version") = PINOCCHIO_VERSION;
  m.attr("casadi_version") = CASADI_VERSION_STRING;
}
