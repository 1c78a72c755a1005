#pragma once
// Motion sickness incidence (MSI, % of passengers expected to be sick) from the
// 6-DOF subjective vertical conflict model (Inoue, Liu & Wada 2023 "IN1";
// earlier set: Wada, Fujisawa & Doi 2018). docs/SICKNESS.md has the equations.
//
// Inputs in the head frame (x forward, y left, z up): specific force f = a - g_world
// (reads +9.81 on z upright at rest, m/s^2) and angular velocity w (rad/s).
// Integration: classical RK4 on all 23 states with the inputs linear between
// samples, in sub-steps of at most `max_step`.
#include "calmride/planner/plan.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace calmride::planner {

enum class SicknessModel { in1, wada2018 };
SicknessModel parse_sickness_model(const std::string& text, const std::string& source);
const char* to_string(SicknessModel model);

struct SicknessParams {
  double k_a, k_w, k_wc, k_vc, k_ac;  // internal-model gains, -
  double tau_d, tau_a;                // semicircular canal time constants, s
  double tau;                         // otolith-to-vertical low-pass, s
  double b;                           // conflict scale, m/s^2
  double tau_i;                       // incidence lag (second order), s
  double p;                           // incidence ceiling, %
  static SicknessParams of(SicknessModel model);
};

struct HeadMotion {
  std::vector<double> t;                          // s, increasing
  std::vector<Eigen::Vector3d> specific_force;    // m/s^2, head frame
  std::vector<Eigen::Vector3d> angular_velocity;  // rad/s, head frame
  void add(double time, const Eigen::Vector3d& f, const Eigen::Vector3d& w);
  std::size_t size() const { return t.size(); }
};

// The vehicle's motion at its centre of mass, sampled (a drive log or a plan).
struct VehicleMotion {
  std::vector<double> t;                      // s
  std::vector<double> roll, pitch;            // rad (ISO 8855: roll about x, pitch about y)
  std::vector<double> yaw_rate;               // rad/s about the world z axis
  std::vector<Eigen::Vector3d> acceleration;  // m/s^2 in the heading frame (x along the heading, z up), gravity-free
};
// The head's motion for a seat at `seat` (m, vehicle frame, from the centre of
// mass): angular velocity from the Euler-angle rates, specific force with the
// lever-arm terms w' x r + w x (w x r). The head is fixed to the chassis (no head tilt).
HeadMotion head_motion(const VehicleMotion& vehicle, const Eigen::Vector3d& seat);
// The plan's motion as the planner models it, sampled every `period` s: per
// segment constant a_x, a_y and yaw rate v_mean kappa; level (no roll, pitch, a_z).
VehicleMotion planned_motion(const Plan& plan, double period = 0.01);
// A level drive from heading (rad) and vehicle-frame a_x, a_y (m/s^2) samples,
// its yaw rate from the heading's central differences (a reconstructed human drive).
VehicleMotion planar_motion(const std::vector<double>& t, const std::vector<double>& heading,
                            const std::vector<double>& ax, const std::vector<double>& ay);
// Front passenger of a left-hand-drive car: 0.2 m behind, 0.37 m right of and
// 0.65 m above the centre of mass (documented in docs/SICKNESS.md).
Eigen::Vector3d default_seat();

struct SicknessTrace {
  std::vector<double> t, msi;                                       // s, % (at the recorded samples)
  std::vector<double> conflict;                                     // |v_s - v^_s|, m/s^2
  std::vector<Eigen::Vector3d> sensed_vertical, internal_vertical;  // v_s, v^_s, m/s^2
};
struct SicknessIntegration {
  // The motion driven `laps` times back to back; each lap starts one sample
  // period (the first one's) after the previous one ends.
  int laps = 1;
  double max_step = 0.01;      // s, RK4 sub-step
  double record_period = 0.0;  // s between recorded samples (0: every input sample)
};
// Throws std::invalid_argument on fewer than two samples or non-increasing time.
SicknessTrace predict_sickness(const HeadMotion& motion, const SicknessParams& params,
                               const SicknessIntegration& integration = {});

// What every drive is scored with: the model and where the passenger sits.
struct SicknessOptions {
  SicknessModel model = SicknessModel::in1;
  Eigen::Vector3d seat = default_seat();  // m, vehicle frame from the centre of mass
};
SicknessTrace predict_sickness(const VehicleMotion& motion, const SicknessOptions& options,
                               const SicknessIntegration& integration = {});
// MSI at the end of `laps` laps of the motion, %.
double final_msi(const VehicleMotion& motion, const SicknessOptions& options, int laps = 1);

struct SicknessSummary {
  double msi_final = 0.0, msi_peak = 0.0;          // %
  std::vector<std::pair<int, double>> msi_at_min;  // (minutes, %) at 10, 30, 60, 120 min where reached
  double duration = 0.0;                           // s
};
SicknessSummary summarise(const SicknessTrace& trace);

}  // namespace calmride::planner
