#pragma once
// Finding the weight W whose plan has a target travel time. T(W) falls as W
// grows: bracket the target by factors of 4, then regula falsi (Illinois) on
// log W. Shared by the integral and receding-horizon planners and by drives.
#include "calmride/core/input_error.hpp"
#include "calmride/core/json_fields.hpp"

#include <cmath>
#include <functional>
#include <string>

namespace calmride::planner {

// The weights W a plan may have (m^2/s^4): the range the search covers, and every W's.
inline constexpr double kMinWeight = 1e-6, kMaxWeight = 1e6;

// Attempt: any type with members `double log_weight` and `double travel_time`.
// solve(log_w, nearest) runs one attempt; `nearest` is the earlier attempt
// closest to the target (nullptr for the first), for warm starts.
// `source` names the request in messages.
template <class Attempt>
Attempt search_weight(double target, double tolerance, double first_weight,
                      const std::function<Attempt(double, const Attempt*)>& solve, bool& converged,
                      const std::string& source) {
  if (!(target > 0.0) || !std::isfinite(target))
    throw InputError(source, "target_time", number_text(target), "must be a positive number of seconds");
  const double log_min = std::log(kMinWeight), log_max = std::log(kMaxWeight), step = std::log(4.0);
  converged = true;
  Attempt first = solve(std::log(first_weight), nullptr);
  if (std::abs(first.travel_time - target) <= tolerance) return first;
  const bool too_slow = first.travel_time > target;
  Attempt slow = first, fast = first;
  Attempt* moving = too_slow ? &fast : &slow;
  while ((moving->travel_time > target) == too_slow) {
    const double next = moving->log_weight + (too_slow ? step : -step);
    if (next < log_min || next > log_max)
      throw InputError(source, "target_time", number_text(target),
                       "is not reachable: travel time reaches " + number_text(moving->travel_time) +
                           " s at W = " + number_text(std::exp(moving->log_weight)));
    (too_slow ? slow : fast) = *moving;
    *moving = solve(next, moving);
    if (std::abs(moving->travel_time - target) <= tolerance) return *moving;
  }
  double f_slow = slow.travel_time - target, f_fast = fast.travel_time - target;
  int side = 0;
  for (int iteration = 0; iteration < 40; ++iteration) {
    double log_w = (slow.log_weight * f_fast - fast.log_weight * f_slow) / (f_fast - f_slow);
    if (!std::isfinite(log_w)) log_w = 0.5 * (slow.log_weight + fast.log_weight);
    Attempt a = solve(log_w, std::abs(f_slow) < std::abs(f_fast) ? &slow : &fast);
    const double f = a.travel_time - target;
    if (std::abs(f) <= tolerance) return a;
    if (f > 0.0) {
      slow = a, f_slow = f;
      if (side == +1) f_fast /= 2.0;
      side = +1;
    } else {
      fast = a, f_fast = f;
      if (side == -1) f_slow /= 2.0;
      side = -1;
    }
  }
  converged = false;
  return std::abs(slow.travel_time - target) < std::abs(fast.travel_time - target) ? slow : fast;
}

}  // namespace calmride::planner
