#pragma once
// Which lateral controller, and the gains of every controller.
#include "calmride/core/enum_names.hpp"
#include "calmride/core/fields.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <string>

namespace calmride::tracking {

enum class Controller { stanley, pure_pursuit, lqr, mpc };
inline constexpr std::array<core::EnumName<Controller>, 4> controller_names{{{"stanley", Controller::stanley},
                                                                             {"pure-pursuit", Controller::pure_pursuit},
                                                                             {"lqr", Controller::lqr},
                                                                             {"mpc", Controller::mpc}}};
Controller parse_controller(const std::string& text,
                            const std::string& source);  // "stanley" | "pure-pursuit" | "lqr" | "mpc", else InputError
const char* to_string(Controller controller);

// The MPC's prediction model: the kinematic bicycle, or the dynamic (linear-tire) bicycle's error dynamics.
enum class MpcModel { kinematic, dynamic };
inline constexpr std::array<core::EnumName<MpcModel>, 2> mpc_model_names{
    {{"kinematic", MpcModel::kinematic}, {"dynamic", MpcModel::dynamic}}};

// Gains of every controller (JSON file with these sections and keys; all optional).
struct Gains {
  struct {
    double lookahead_time = 0.5;  // s, lookahead = max(min_lookahead, lookahead_time * v)
    double min_lookahead = 3.0;   // m
  } pure_pursuit;
  struct {
    double gain = 2.5;       // 1/s, cross-track gain k in atan(k e / (v + softening))
    double softening = 1.0;  // m/s
  } stanley;
  struct {
    double q_lateral = 1.0;  // 1/m^2
    double q_heading = 1.0;  // 1/rad^2
    double r_steer = 4.0;    // 1/rad^2
  } lqr;
  // Linear time-varying MPC (docs/TRACKING.md): per-step costs as the LQR's, over
  // `horizon` steps of `dt`, with the car's steering and steering-rate limits.
  struct {
    MpcModel model = MpcModel::kinematic;
    int horizon = 20;                // steps (1 s at dt = 0.05 s; docs/TRACKING.md for the choice)
    double dt = 0.05;                // s per step
    double q_lateral = 1.0;          // 1/m^2
    double q_heading = 1.0;          // 1/rad^2
    double r_steer = 4.0;            // 1/rad^2, on the command's departure from the steady-state steer
    double r_steer_rate = 0.0;       // s^2/rad^2, on ((u_k - u_k-1) / dt)^2
    double terminal = 1.0;           // terminal cost: this times the LQR's stationary Riccati cost
    double max_lateral_accel = 0.0;  // m/s^2 on the predicted motion; 0: none
    // s the reference is read further ahead, for delays the model leaves out (the
    // command's hold over a control step, the tires' and body's lag); measured, docs/TRACKING.md.
    double preview_delay = 0.09;
  } mpc;
  struct {
    double kp = 1.0;  // 1/s on the speed error
    double ki = 0.2;  // 1/s^2 on its integral
    double ks = 0.5;  // 1/s^2 on the along-track (time) error, keeps the car on schedule
  } longitudinal;
  bool understeer_feedforward = true;  // add K v^2 kappa to the steering feedforward
  double control_dt = 0.01;            // s
};

// The one list of Gains fields (core/fields.hpp): JSON keys, rules.
template <class Self, class Visitor, core::FieldsOf<Self, Gains> = 0>
void visit_fields(Self& g, Visitor&& v) {
  using core::Rule;
  v("pure_pursuit.lookahead_time", g.pure_pursuit.lookahead_time, Rule::positive);
  v("pure_pursuit.min_lookahead", g.pure_pursuit.min_lookahead, Rule::positive);
  v("stanley.gain", g.stanley.gain, Rule::positive);
  v("stanley.softening", g.stanley.softening, Rule::positive);
  v("lqr.q_lateral", g.lqr.q_lateral, Rule::positive);
  v("lqr.q_heading", g.lqr.q_heading, Rule::non_negative);
  v("lqr.r_steer", g.lqr.r_steer, Rule::positive);
  v("mpc.model", g.mpc.model, mpc_model_names);
  v("mpc.horizon", g.mpc.horizon, Rule::positive);
  v("mpc.dt", g.mpc.dt, Rule::positive);
  v("mpc.q_lateral", g.mpc.q_lateral, Rule::positive);
  v("mpc.q_heading", g.mpc.q_heading, Rule::non_negative);
  v("mpc.r_steer", g.mpc.r_steer, Rule::positive);
  v("mpc.r_steer_rate", g.mpc.r_steer_rate, Rule::non_negative);
  v("mpc.terminal", g.mpc.terminal, Rule::non_negative);
  v("mpc.max_lateral_accel", g.mpc.max_lateral_accel, Rule::non_negative);
  v("mpc.preview_delay", g.mpc.preview_delay, Rule::non_negative);
  v("longitudinal.kp", g.longitudinal.kp, Rule::non_negative);
  v("longitudinal.ki", g.longitudinal.ki, Rule::non_negative);
  v("longitudinal.ks", g.longitudinal.ks, Rule::non_negative);
  v("understeer_feedforward", g.understeer_feedforward);
  v("control_dt", g.control_dt, Rule::positive);
}

Gains read_gains(const std::string& path);
// The same from a JSON object; `source` names it in messages.
Gains gains_from_json(const nlohmann::json& object, const std::string& source);
void validate(const Gains& gains, const std::string& source);
nlohmann::json to_json(const Gains& gains);  // readable by read_gains

}  // namespace calmride::tracking
