#pragma once
// Which lateral controller, and the gains of every controller.
#include <string>

namespace calmride::tracking {

enum class Controller { stanley, pure_pursuit, lqr };
Controller parse_controller(const std::string& text, const std::string& source);  // "stanley" | "pure-pursuit" | "lqr", else InputError
const char* to_string(Controller controller);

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
  struct {
    double kp = 1.0;  // 1/s on the speed error
    double ki = 0.2;  // 1/s^2 on its integral
    double ks = 0.5;  // 1/s^2 on the along-track (time) error, keeps the car on schedule
  } longitudinal;
  bool understeer_feedforward = true;  // add K v^2 kappa to the steering feedforward (tire model)
  double control_dt = 0.01;            // s
};
Gains read_gains(const std::string& path);
void validate(const Gains& gains, const std::string& source);

}  // namespace calmride::tracking
