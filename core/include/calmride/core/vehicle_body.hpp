#pragma once
// The default car's body (m): the one place its size is written. VehicleParams
// defaults to it, and so do scenarios that do not give a vehicle width.
namespace calmride::core {

struct VehicleBody {
  double length = 4.5;  // m, centred between the axles
  double width = 1.87;  // m
};

}  // namespace calmride::core
