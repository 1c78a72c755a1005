#pragma once
// How an inner numerical method stopped (the tracking QP, the centre-line smoothing):
// one vocabulary, as the planner's SolveStatus is the NLP solvers'.
#include "calmride/core/enum_names.hpp"

#include <array>

namespace calmride::core {

enum class MethodStatus {
  converged,             // to its tolerance (or its fixed point)
  iteration_limit,       // stopped at its iteration or round limit
  factorisation_failed,  // a linear system it had to solve was singular or indefinite
  stalled,               // its steps became too short to make progress
};
inline constexpr std::array<EnumName<MethodStatus>, 4> method_status_names{
    {{"converged", MethodStatus::converged},
     {"iteration_limit", MethodStatus::iteration_limit},
     {"factorisation_failed", MethodStatus::factorisation_failed},
     {"stalled", MethodStatus::stalled}}};
inline const char* to_string(MethodStatus s) { return enum_name(method_status_names, s); }

}  // namespace calmride::core
