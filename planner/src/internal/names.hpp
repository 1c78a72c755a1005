#pragma once
// Text names of the planner's enums (files and command line).
#include "calmride/core/enum_names.hpp"
#include "calmride/planner/options.hpp"
#include "calmride/planner/problem.hpp"

namespace calmride::planner {

inline constexpr std::array<core::EnumName<Objective>, 2> objective_names{
    {{"ms", Objective::ms}, {"ma", Objective::ma}}};

}  // namespace calmride::planner
