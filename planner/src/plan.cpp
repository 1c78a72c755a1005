#include "calmride/planner/plan.hpp"

#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <cmath>

namespace calmride::planner {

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
