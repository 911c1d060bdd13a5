// tturt._core: the plant, the simulator, the run metrics and the benchmark's bare RK4.
#include "core_util.hpp"

namespace py = pybind11;
using namespace tturt;
using namespace tturt::bind;

namespace {

// A Python progress(done, total) as the core's callback, called with the GIL for the call
// only; False or an exception stops the run (the exception restored, to be re-raised once
// the run has stopped). None: no callback.
std::string TypeName(const py::handle& value) { return py::str(py::type::handle_of(value).attr("__name__")); }

// Item `index` of a batch run's tuple as T, or a TypeError naming it (pybind's own cast
// error names no item and, in a release build, no type).
template <class T>
T ItemOf(const py::tuple& run, std::size_t index, const std::string& field, const char* what) {
  try {
    return run[index].cast<T>();
  } catch (const py::cast_error&) {
    throw py::type_error(field + "[" + std::to_string(index) + "]: must be " + what + ", got " +
                         TypeName(run[index]));
  }
}

SimulationProgress ProgressOf(const py::object& progress) {
  if (progress.is_none()) return {};
  return [&progress](std::int64_t done, std::int64_t total) {
    py::gil_scoped_acquire gil;
    try {
      const py::object go_on = progress(done, total);
      return go_on.is_none() || go_on.cast<bool>();
    } catch (py::error_already_set& e) {
      e.restore();
      return false;
    }
  };
}

}  // namespace

void ExposeSimulation(py::module_& m) {
  // --- plant and simulator --------------------------------------------------
  py::class_<PlantParams>(m, "PlantParams", "The simulated vehicle: dynamics, thrusters, tilt servo, disturbance.")
      .def(py::init<>())
      .def_readwrite("vehicle", &PlantParams::vehicle, "VehicleParams of the simulated vehicle")
      .def_readwrite("thrusters", &PlantParams::thrusters, "ThrusterParams: limit, lag, failures")
      .def_readwrite("servo", &PlantParams::servo, "TiltServoParams: the tilt profile")
      .def_readwrite("disturbance", &PlantParams::disturbance, "Disturbance: body wrench and current")
      .def_readwrite("restrict_xy_in_vertical", &PlantParams::restrict_xy_in_vertical,
                     "the paper's simplification: u = v = 0, x, y held while commanded vertical")
      .def("validate", &PlantParams::Validate, "Raises ValueError naming the first bad field.");
  py::class_<PlantState>(m, "PlantState", "The plant's state: pose, velocity, thrust, servo.")
      .def(py::init<>())
      .def_readwrite("eta", &PlantState::eta, "pose, m and rad (NED, ZYX Euler)")
      .def_readwrite("nu", &PlantState::nu, "body velocity, m/s and rad/s")
      .def_readwrite("thrust", &PlantState::thrust, "N, the thrusters' actual forces (after lag and limit)")
      .def_readwrite("servo", &PlantState::servo, "TiltServoState of the tilt");
  py::class_<Plant>(m, "Plant", "Dynamics + servo + thrusters, fixed-step RK4.")
      .def(py::init<const PlantParams&>(), py::arg("params"))
      .def("command_tilt", &Plant::CommandTilt, py::arg("state"), py::arg("alpha"), py::arg("t"), "starts a tilt move to alpha at t")
      .def("step", py::overload_cast<PlantState&, const Vector4&, double, double>(&Plant::Step, py::const_), py::arg("state"), py::arg("f_cmd"), py::arg("t"), py::arg("h"), "one RK4 step of h from t with f_cmd")
      .def("step", py::overload_cast<PlantState&, const Vector4&, double, double, const Vector6&>(&Plant::Step, py::const_),
           py::arg("state"), py::arg("f_cmd"), py::arg("t"), py::arg("h"), py::arg("body_wrench"),
           "the same step with body_wrench (N, N m) in place of the disturbance's (the predictive rollouts')")
      .def("advance_in_current", &Plant::AdvanceInCurrent, py::arg("state"), py::arg("f_cmd"), py::arg("first_step"),
           py::arg("steps"), py::arg("h"), py::arg("current_ned"), "advance() in this current (m/s, NED)")
      .def("advance", &Plant::Advance, py::arg("state"), py::arg("f_cmd"), py::arg("first_step"), py::arg("steps"),
           py::arg("h"), "`steps` steps with f_cmd held, step j from t = (first_step + j) h; = as many step() calls")
      .def("tilt_angle", &Plant::TiltAngle, py::arg("state"), py::arg("t"), "the servo's angle at t, rad")
      .def_static("healthy", &Plant::Healthy, py::arg("state"), "finite and within the model's domain (|pitch| < 85 deg)");
  py::class_<SensorNoise>(m, "SensorNoise", "Gaussian noise on the state the controller sees.")
      .def(py::init<>())
      .def_readwrite("eta_std", &SensorNoise::eta_std, "std of the Gaussian noise on eta, m and rad")
      .def_readwrite("nu_std", &SensorNoise::nu_std, "std of the noise on nu, m/s and rad/s")
      .def_readwrite("seed", &SensorNoise::seed, "seed of the noise's generator");
  py::class_<SimulationParams>(m, "SimulationParams", "A closed-loop run's length, step, noise and convergence test.")
      .def(py::init<>())
      .def_readwrite("t_end", &SimulationParams::t_end, "s")
      .def_readwrite("step", &SimulationParams::step, "RK4 step, s")
      .def_readwrite("noise", &SimulationParams::noise, "SensorNoise on what the controller sees (the record keeps the true state)")
      .def_readwrite("convergence_window", &SimulationParams::convergence_window,
                     "s: converged looks at the ticks with t >= t_last - window + 1e-12")
      .def_readwrite("allowable_dimless", &SimulationParams::allowable_dimless,
                     "converged: every dimensionless error below this over the window")
      .def_readwrite("record_every", &SimulationParams::record_every,
                     "record every Nth control tick (0: none, metrics only)")
      .def("validate", &SimulationParams::Validate, "Raises ValueError naming the first bad field.");
  py::class_<SimulationMetrics>(m, "SimulationMetrics", "Run metrics of every control tick, computed in the run.")
      .def(py::init<>())
      .def_readonly("converged", &SimulationMetrics::converged, "every dimensionless error below allowable_dimless over the convergence window")
      .def_readonly("final_max_dimless", &SimulationMetrics::final_max_dimless, "inf after a divergence")
      .def_readonly("mean_error_norm", &SimulationMetrics::mean_error_norm, "inf after a divergence")
      .def_readonly("switches", &SimulationMetrics::switches, "configuration changes (tilts started)")
      .def_readonly("diverged_tick", &SimulationMetrics::diverged_tick, "first tick not simulated, or -1")
      .def_readonly("steady_offset", &SimulationMetrics::steady_offset,
                    "|mean e_i| over the convergence window, m and rad (NaN: diverged, or no signed errors)")
      .def(py::pickle(  // results carrying their metrics go to worker processes
          [](const SimulationMetrics& m) {
            return py::make_tuple(m.converged, m.final_max_dimless, m.mean_error_norm, m.switches, m.diverged_tick,
                                  m.steady_offset);
          },
          [](const py::tuple& state) {
            if (state.size() != 6) throw std::invalid_argument("SimulationMetrics: bad pickle state");
            SimulationMetrics m;
            m.converged = state[0].cast<bool>();
            m.final_max_dimless = state[1].cast<double>();
            m.mean_error_norm = state[2].cast<double>();
            m.switches = state[3].cast<std::int64_t>();
            m.diverged_tick = state[4].cast<std::int64_t>();
            m.steady_offset = state[5].cast<Vector6>();
            return m;
          }))
      .def("__repr__", [](const SimulationMetrics& m) {
        return "SimulationMetrics(converged=" + std::string(m.converged ? "True" : "False") +
               ", final_max_dimless=" + std::to_string(m.final_max_dimless) +
               ", mean_error_norm=" + std::to_string(m.mean_error_norm) + ", switches=" + std::to_string(m.switches) +
               ", diverged_tick=" + std::to_string(m.diverged_tick) + ")";
      });
  py::class_<SimulationLog>(m, "SimulationLog",
                            "One row per recorded control tick (every record_every-th; docs/model.md, Timing).")
      .def_readonly("t", &SimulationLog::t, "s, (N,)")
      .def_readonly("eta", &SimulationLog::eta, "(N, 6) pose, m and rad")
      .def_readonly("nu", &SimulationLog::nu, "(N, 6) body velocity")
      .def_readonly("alpha", &SimulationLog::alpha, "(N,) measured tilt angle, rad")
      .def_readonly("thrust", &SimulationLog::thrust, "(N, 4) thrust commanded, N")
      .def_readonly("configuration", &SimulationLog::configuration, "(N,) 0 horizontal, 1 vertical")
      .def_readonly("tilting", &SimulationLog::tilting, "(N,) a tilt under way")
      .def_readonly("dimless", &SimulationLog::dimless, "(N, 6) |e_i| / ref_i")
      .def_readonly("switches", &SimulationLog::switches, "tilts started in the run")
      .def_readonly("diverged_tick", &SimulationLog::diverged_tick, "first tick not simulated (the model's domain left), or -1")
      .def_readonly("rk4_steps", &SimulationLog::rk4_steps, "RK4 steps integrated")
      .def_readonly("rollout_steps", &SimulationLog::rollout_steps,
                    "the predictive policy's rollouts' RK4 steps (of the controller's model)")
      // A copy: a reference would keep the whole log (its arrays) alive as long as the metrics.
      .def_property_readonly("metrics", [](const SimulationLog& log) { return log.metrics; },
                             "SimulationMetrics of every tick, recorded or not");
  m.def("bare_rk4", [](std::int64_t steps, const Vector6& eta0, const Vector6& nu0, const Vector6& tau, double h,
                       std::int64_t repeats) {
    if (steps < 0) throw std::invalid_argument("steps: must be >= 0, got " + std::to_string(steps));
    if (repeats < 1) throw std::invalid_argument("repeats: must be >= 1, got " + std::to_string(repeats));
    BareState end;
    for (std::int64_t r = 0; r < repeats; ++r) end = BareRk4(BareState{eta0, nu0}, tau, h, steps);
    return std::make_pair(end.eta, end.nu);
  }, py::arg("steps"), py::arg("eta0") = Vector6::Zero(), py::arg("nu0") = Vector6::Zero(),
        py::arg("tau") = Vector6::Zero(), py::arg("h") = 0.001, py::arg("repeats") = 1,
        py::call_guard<py::gil_scoped_release>(),
        "The benchmark's scalar limit: `steps` bare RK4 steps of the default vehicle from (eta0, nu0) under the\n"
        "constant body force/moment tau (no servo, thrusters, controller or record), `repeats` times over from\n"
        "the same start; returns the final (eta, nu).");
  m.def("bare_rk4_real", [](std::int64_t steps, const Vector6& eta0, const Vector6& nu0, const Vector4& thrust0,
                            const Matrix64& b, const Vector4& f_cmd, double time_constant, const Vector3& current,
                            const Vector3& cg_offset, double weight, std::int64_t noise_every, std::uint64_t seed,
                            double h, std::int64_t repeats) {
    if (steps < 0) throw std::invalid_argument("steps: must be >= 0, got " + std::to_string(steps));
    if (repeats < 1) throw std::invalid_argument("repeats: must be >= 1, got " + std::to_string(repeats));
    if (!(time_constant > 0.0)) throw std::invalid_argument("time_constant: must be > 0 s");
    if (noise_every < 0) throw std::invalid_argument("noise_every: must be >= 0");
    BareTerms terms;
    terms.b = b;
    terms.f_cmd = f_cmd;
    terms.time_constant = time_constant;
    terms.current_ned = current;
    terms.cg_offset = cg_offset;
    terms.weight = weight;
    terms.noise_every = noise_every;
    terms.seed = seed;
    BareState end;
    Vector4 thrust = thrust0;
    for (std::int64_t r = 0; r < repeats; ++r) {
      thrust = thrust0;
      end = BareRk4Real(BareState{eta0, nu0}, thrust, terms, h, steps);
    }
    return std::make_tuple(end.eta, end.nu, thrust);
  }, py::arg("steps"), py::kw_only(), py::arg("eta0"), py::arg("nu0"), py::arg("thrust0"), py::arg("b"),
        py::arg("f_cmd"), py::arg("time_constant"), py::arg("current"), py::arg("cg_offset"), py::arg("weight"),
        py::arg("noise_every") = 0, py::arg("seed") = 0, py::arg("h") = 0.001, py::arg("repeats") = 1,
        py::call_guard<py::gil_scoped_release>(),
        "The benchmark's scalar limit of a real-water run: bare_rk4 with the thrust lag (the thrust a state), a\n"
        "constant current, the CG offset's restoring moments and twelve normal draws every noise_every steps;\n"
        "returns the final (eta, nu, thrust).");
  m.def("dimensionless_errors",
        [](const Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>& eta,
           const Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>& eta_d, const SwitchingController& c) {
          if (eta.rows() != eta_d.rows())
            throw std::invalid_argument("eta_d: " + std::to_string(eta_d.rows()) + " rows for " +
                                        std::to_string(eta.rows()) + " poses");
          Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> out(eta.rows(), 6);
          for (Eigen::Index k = 0; k < eta.rows(); ++k)  // the controller's own definition, row by row
            out.row(k) = c.Dimensionless(SwitchingController::Error(eta.row(k).transpose(), eta_d.row(k).transpose()))
                             .transpose();
          return out;
        },
        py::arg("eta"), py::arg("eta_d"), py::arg("controller"),
        "(N, 6) |e_i| / ref_i of poses eta (N, 6) against set points eta_d (N, 6), by the controller's\n"
        "Dimensionless(Error(...)), in one call.");
  m.def("run_metrics", &RunMetrics, py::arg("t"), py::arg("dimless"), py::arg("switches") = 0,
        py::arg("diverged_tick") = -1, py::arg("convergence_window") = 10.0, py::arg("allowable_dimless") = 1.0,
        py::arg("errors") = RowMatrix<6>(0, 6),
        "The metrics of recorded ticks t (N,) and their dimensionless errors (N, 6): what simulate computes\n"
        "on the fly, for states recorded elsewhere (diverged_tick >= 0: a divergence). With the signed\n"
        "errors (N, 6; m, rad), the steady offset too.");
  m.def("tracking_errors",
        [](const RowMatrix<6>& eta, const RowMatrix<6>& eta_d) {
          if (eta.rows() != eta_d.rows())
            throw std::invalid_argument("eta_d: " + std::to_string(eta_d.rows()) + " rows for " +
                                        std::to_string(eta.rows()) + " poses");
          RowMatrix<6> out(eta.rows(), 6);
          for (Eigen::Index k = 0; k < eta.rows(); ++k)
            out.row(k) = SwitchingController::Error(eta.row(k).transpose(), eta_d.row(k).transpose()).transpose();
          return out;
        },
        py::arg("eta"), py::arg("eta_d"),
        "(N, 6) e = eta_d - eta of poses eta (N, 6) against set points eta_d (N, 6), angles wrapped: the\n"
        "controller's Error, row by row.");
  m.attr("RECORD_BYTES_PER_TICK") = kRecordBytesPerTick;
  m.attr("MAX_RECORD_BYTES") = kMaxRecordBytes;
  m.def("simulate",
        [](const PlantParams& plant, const SwitchingController& controller, const Vector6& eta0, const Vector6& eta_d,
           const SimulationParams& sim, py::object progress) {
          const SimulationProgress callback = ProgressOf(progress);
          SimulationLog log;
          {
            py::gil_scoped_release release;
            try {
              log = Simulate(plant, controller, eta0, eta_d, sim, callback);
            } catch (const SimulationCancelled&) {
              py::gil_scoped_acquire gil;
              if (PyErr_Occurred()) throw py::error_already_set();
              throw std::runtime_error("simulation stopped by its progress callback");
            }
          }
          return log;
        },
        py::arg("plant"), py::arg("controller"), py::arg("eta0"), py::arg("eta_d"), py::arg("sim"),
        py::arg("progress") = py::none(),
        "Closed loop from rest at eta0 to eta_d; the whole run in one call, GIL released. progress(done,\n"
        "total) is called every PROGRESS_TICKS ticks (with the GIL) and stops the run by returning False\n"
        "(RuntimeError) or raising (that exception, e.g. KeyboardInterrupt).");
  m.def("simulate_batch",
        [](const py::list& runs, int lanes, py::object progress) {
          // The runs' structs stay referenced by `runs` (the caller's list) while the batch runs.
          std::vector<BatchRun> batch;
          batch.reserve(runs.size());
          for (std::size_t i = 0; i < runs.size(); ++i) {
            const std::string field = "runs[" + std::to_string(i) + "]";
            if (!py::isinstance<py::tuple>(runs[i]))
              throw py::type_error(field + ": must be a tuple (plant, controller, eta0, eta_d, sim), got " +
                                   TypeName(runs[i]));
            const py::tuple run = runs[i].cast<py::tuple>();
            if (run.size() != 5)
              throw std::invalid_argument(field + ": must be (plant, controller, eta0, eta_d, sim), got " +
                                          std::to_string(run.size()) + " items");
            batch.push_back(BatchRun{ItemOf<const PlantParams*>(run, 0, field, "a PlantParams"),
                                     ItemOf<const SwitchingController*>(run, 1, field, "a SwitchingController"),
                                     ItemOf<Vector6>(run, 2, field, "6 numbers (eta0)"),
                                     ItemOf<Vector6>(run, 3, field, "6 numbers (eta_d)"),
                                     ItemOf<const SimulationParams*>(run, 4, field, "a SimulationParams")});
          }
          const SimulationProgress callback = ProgressOf(progress);
          std::vector<SimulationLog> logs;
          {
            py::gil_scoped_release release;
            try {
              logs = SimulateBatch(batch, lanes, callback);
            } catch (const SimulationCancelled&) {
              py::gil_scoped_acquire gil;
              if (PyErr_Occurred()) throw py::error_already_set();
              throw std::runtime_error("batch stopped by its progress callback");
            }
          }
          return logs;
        },
        py::arg("runs"), py::arg("lanes") = 0, py::arg("progress") = py::none(),
        "The batched engine: runs, a list of (plant, controller, eta0, eta_d, sim) as simulate takes them,\n"
        "advanced `lanes` at a time (1, 2, 4 or 8; 0: batch_lanes(), the widest this CPU has); returns their\n"
        "logs in order, each identical to simulate's. progress(done, total) is told the runs finished.");
  m.def("batch_lanes", &WidestBatchLanes, "The lanes of the widest pack this CPU has: 8 (AVX-512F), 4 (AVX2) or 2.");
  m.def("batch_instruction_set", &BatchInstructionSet,
        "The instruction set the batched engine uses on this CPU, chosen at run time: avx512f, avx2 or sse2;\n"
        "the environment variable TTURT_MAX_ISA (one of those names) caps it.");
  m.attr("PROGRESS_TICKS") = kProgressTicks;
  m.attr("MAX_TILT_DURATION") = kMaxTiltDuration;  // s, the longest T_tilt any part takes
  m.attr("MAX_TYPED_POSITION") = kMaxTypedPosition;  // m, on a command line
  m.attr("MAX_TYPED_ANGLE_DEG") = kMaxTypedAngleDeg;  // deg, on a command line
  m.def("check_typed_pose", &CheckTypedPose, py::arg("option"), py::arg("typed"),
        "A pose typed on a command line [x, y, z m, roll, pitch, yaw deg]: ValueError naming `option` for a\n"
        "value that is not finite, a position over MAX_TYPED_POSITION or an angle over MAX_TYPED_ANGLE_DEG.");
}
