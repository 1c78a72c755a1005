#pragma once
// Linear time-varying MPC for steering (docs/TRACKING.md "MPC"): the path-error
// dynamics of a kinematic or dynamic bicycle with the steering lag, linearised
// at the car's speed and driven by the previewed curvature, condensed onto the
// commands u_0 .. u_N-1 and solved as a QP (qp.hpp) every control step.
#include "calmride/tracking/controllers.hpp"
#include "qp.hpp"

#include <Eigen/Core>

#include <deque>
#include <map>
#include <vector>

namespace calmride::tracking::internal {

// The prediction model at one speed: x_k+1 = A x_k + B u_k + F f_k, where f_k is
// the continuous affine term of step k (curvature and slip), and what the QP
// needs of it over the horizon.
struct MpcModelAt {
  int n = 0;                       // states: kinematic [e_y, e_psi, delta], dynamic [e_y, e_y', e_psi, e_psi', delta]
  double speed = 0.0;              // m/s it is linearised at
  Eigen::MatrixXd a, f;            // n x n
  Eigen::VectorXd b;               // n
  Eigen::MatrixXd a_ctrl, f_ctrl;  // the same over one control step (the dead-time prediction)
  Eigen::VectorXd b_ctrl;
  Eigen::MatrixXd q;         // n x n stage cost on the lateral and heading errors
  Eigen::MatrixXd terminal;  // n x n: the stationary Riccati cost times the terminal weight
  Eigen::MatrixXd inputs;    // (n N) x N: the states x_1..x_N's response to the commands
  QpProblem qp;              // the Hessian and the constraint rows (bounds set per solve)
};

class Mpc final : public LateralController {
 public:
  Mpc(const Gains& gains, const vehicle::VehicleParams& params);
  double step(const ReferenceSample& ref, const vehicle::State& state, double dt) override;
  std::optional<ControllerStatistics> statistics() const override;

  // The last step's QP and its solution (for tests against other solvers).
  const QpProblem& last_problem() const { return *last_problem_; }
  const QpSolution& last_solution() const { return last_; }
  MpcModelAt& model_at(double speed, double control_dt);  // cached by 0.5 m/s speed bin

 private:
  Eigen::VectorXd measured_state(const ReferenceSample& ref, const vehicle::State& s, double kappa) const;
  double effective_wheelbase(double v) const;  // L + K v^2: the kinematic model's yaw gain v / (L + K v^2)
  double slip_per_steer(double v) const;       // kinematic: body slip angle per road-wheel angle
  double steady_steer(double v, double kappa) const;
  Eigen::VectorXd affine(double v, double kappa) const;     // f(kappa) in the model's state space
  Eigen::VectorXd reference(double v, double kappa) const;  // the steady state on a curve of kappa
  Eigen::VectorXd predicted_start(const MpcModelAt& m, Eigen::VectorXd x, double kappa) const;
  // Curvature at the start of each step k = 0..N, and a steer lag further on (the commands' reference).
  struct Preview {
    std::vector<double> kappa, kappa_lead;
  };
  void set_gradient_and_bounds(MpcModelAt& m, const Eigen::VectorXd& x0, const Preview& preview);
  MpcModelAt build(double speed, double control_dt) const;
  void add_constraint_rows(MpcModelAt& m) const;
  double fallback_command(double dt);

  decltype(Gains::mpc) gains_;
  vehicle::VehicleParams params_;
  double understeer_;                // rad/(m/s^2) fed forward (0 without understeer feedforward)
  std::map<int, MpcModelAt> cache_;  // by 0.5 m/s speed bin
  std::deque<double> pending_;       // commands inside the steering dead time, oldest first
  Eigen::VectorXd previous_;         // the last solution (warm start, fallback)
  double since_solution_ = 0.0;      // s since previous_ was computed
  double last_command_ = 0.0;
  QpSolution last_;
  const QpProblem* last_problem_ = nullptr;
  std::vector<double> solve_ms_;
  std::vector<int> iterations_;
  int fallbacks_ = 0;
  std::array<int, core::method_status_names.size()> failures_{};  // fallbacks by the QP's status
};

}  // namespace calmride::tracking::internal
