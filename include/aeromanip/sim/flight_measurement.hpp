#pragma once
// Converters from the simulator's quantities to the control side's one measurement type
// (pipeline/measurement.hpp), so no user writes that glue by hand:
//   measurement_from_readings(readings)  what a flight stack would see (sensors, noise, latency)
//   measurement_from_state(state)        the true plant state (privileged; tests and critics)
// Same frames and units on both sides (docs/conventions.md). No heap, no exceptions.

#include <Eigen/Core>

#include "aeromanip/pipeline/measurement.hpp"
#include "aeromanip/sim/randomization.hpp"
#include "aeromanip/sim/sensors.hpp"

namespace aeromanip {
namespace sim {

template <typename Scalar, int N>
inline FlightMeasurement<Scalar, N> measurement_from_readings(
    const SensorReadings<Scalar, N>& r) noexcept {
  FlightMeasurement<Scalar, N> m;
  m.p_WB = r.p_WB;
  m.q_WB = r.q_WB;
  m.v_WB = r.v_WB;
  m.omega_B = r.omega_B;
  m.theta_rad = r.q;
  m.theta_dot_rad_s = r.q_dot;
  m.valid = r.valid;
  return m;
}

template <typename Scalar, int N>
inline FlightMeasurement<Scalar, N> measurement_from_state(
    const PlantState<Scalar, N>& x) noexcept {
  FlightMeasurement<Scalar, N> m;
  m.p_WB = x.p_WB;
  m.q_WB = x.q_WB;
  m.v_WB = x.v_WB;
  m.omega_B = x.omega_B;
  m.theta_rad = x.q;
  m.theta_dot_rad_s = x.q_dot;
  m.valid = x.finite();
  return m;
}

}  // namespace sim
}  // namespace aeromanip
