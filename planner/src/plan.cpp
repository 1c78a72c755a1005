#include "calmride/planner/plan.hpp"
#include "calmride/planner/nlp.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <cmath>

namespace calmride::planner {

const char* to_string(PlanOrigin origin) { return core::enum_name(plan_origin_names, origin); }

const char* to_string(SolveStatus status) {
  switch (status) {
    case SolveStatus::converged:
      return "converged";
    case SolveStatus::acceptable:
      return "acceptable";
    case SolveStatus::iteration_limit:
      return "iteration_limit";
    case SolveStatus::time_limit:
      return "time_limit";
    case SolveStatus::infeasible:
      return "infeasible";
    case SolveStatus::failed:
      return "failed";
  }
  return "failed";
}

AccelerationSeries Plan::series() const {
  AccelerationSeries s;
  for (std::size_t k = 0; k + 1 < rows.size(); ++k) {
    s.dt.push_back(rows[k].dt);
    s.ax.push_back(rows[k].ax);
    s.ay.push_back(rows[k].ay);
  }
  return s;
}

}  // namespace calmride::planner
