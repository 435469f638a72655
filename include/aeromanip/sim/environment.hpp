#pragma once
// One training/evaluation environment: the plant (sim/plant.hpp) plus the sensors the
// controllers read (sim/sensors.hpp), stepped together at the inner-loop rate. reset(seed)
// randomises the plant (the paper's domain randomisation) and re-seeds the sensor noise from the
// same seed, so an episode replays bit for bit. The true state stays available (plant().state())
// for rewards and privileged observations; readings() is what a flight stack would see.
// No heap, no exceptions in reset()/step().

#include <Eigen/Core>
#include <cstdint>

#include "aeromanip/sim/plant.hpp"
#include "aeromanip/sim/sensors.hpp"

namespace aeromanip {
namespace sim {

/// The plant and its sensors stepped together (see the header comment).
template <typename Scalar, int N = 3>
class Environment {
 public:
  /// The plant type.
  using PlantT = Plant<Scalar, N>;
  /// The sensor-suite type.
  using SensorsT = SensorSuite<Scalar, N>;

  /// Both parameter sets must validate (asserted): check plant.validate() and
  /// sensors.validate(plant.control_dt_s, 32) at init time.
  Environment(const PlantParams<Scalar, N>& plant, const SensorParams<Scalar>& sensors)
      : plant_(plant), sensors_(sensors, plant.control_dt_s) {
    sensors_.reset(0, plant_.state());
  }

  /// Randomised plant reset and sensor re-seed from the same seed.
  void reset(std::uint64_t seed) noexcept {
    plant_.reset(seed);
    sensors_.reset(seed, plant_.state());
  }

  /// One inner-loop period: plant step with the commands held, then a sensor update.
  template <typename DT, typename DQ>
  StepStatus step(const Eigen::MatrixBase<DT>& rotor_thrust_cmd_N,
                  const Eigen::MatrixBase<DQ>& joint_torque_cmd_Nm) noexcept {
    const StepStatus st = plant_.step(rotor_thrust_cmd_N, joint_torque_cmd_Nm);
    sensors_.update(plant_.state());
    return st;
  }

  /// The plant (true state, model).
  PlantT& plant() noexcept { return plant_; }
  /// The plant (true state, model).
  const PlantT& plant() const noexcept { return plant_; }
  /// The sensor suite.
  const SensorsT& sensors() const noexcept { return sensors_; }
  /// What a flight stack would see after the last step().
  const SensorReadings<Scalar, N>& readings() const noexcept { return sensors_.readings(); }

 private:
  PlantT plant_;
  SensorsT sensors_;
};

}  // namespace sim
}  // namespace aeromanip
