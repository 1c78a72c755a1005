#pragma once
// Control laws as parts the closed loop steps (esmini's lateral / longitudinal
// domains): each sees one reference sample and the vehicle state per control
// step. Lateral: Stanley, pure pursuit, LQR, MPC; longitudinal: feedforward + PI.
#include "calmride/core/method_status.hpp"
#include "calmride/scenarios/polyline.hpp"
#include "calmride/tracking/gains.hpp"
#include "calmride/vehicle/vehicle.hpp"

#include <array>
#include <memory>
#include <optional>

namespace calmride::tracking {

// The reference at one control step.
struct ReferenceSample {
  const scenarios::Polyline* path = nullptr;  // the path to follow
  scenarios::PathErrors cog;                  // the centre of mass against it (cog.segment: search hint)
  double s = 0.0, v = 0.0, a = 0.0;           // schedule now: arc length m, speed m/s, acceleration m/s^2
  double curvature = 0.0;                     // 1/m, previewed by the steering lag (positive left)
};

// What an optimising controller reports of its solves over a drive (solve times are wall clock).
struct ControllerStatistics {
  int solves = 0, fallbacks = 0;  // fallbacks: failed solves, the previous solution's next command used
  std::array<int, core::method_status_names.size()> fallbacks_by_status{};  // by how the solve stopped
  double iterations_mean = 0.0;
  int iterations_max = 0;
  double solve_ms_median = 0.0, solve_ms_p99 = 0.0, solve_ms_max = 0.0;
};

class LateralController {
 public:
  virtual ~LateralController() = default;
  // Steering command at the road wheels, rad (positive left).
  virtual double step(const ReferenceSample& ref, const vehicle::State& state, double dt) = 0;
  // Solve statistics of controllers that optimise (MPC); none for the others.
  virtual std::optional<ControllerStatistics> statistics() const { return std::nullopt; }
};

class LongitudinalController {
 public:
  virtual ~LongitudinalController() = default;
  // Wheel force command, N: positive drives, negative brakes.
  virtual double step(const ReferenceSample& ref, const vehicle::State& state, double dt) = 0;
};

std::unique_ptr<LateralController> make_lateral_controller(Controller controller, const Gains& gains,
                                                           const vehicle::VehicleParams& params);
std::unique_ptr<LongitudinalController> make_longitudinal_controller(const Gains& gains,
                                                                     const vehicle::VehicleParams& params);

}  // namespace calmride::tracking
