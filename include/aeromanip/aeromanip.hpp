#pragma once
// Umbrella header: everything on a flight stack's control path (geometry, kinematics, filters,
// control, policy evaluation, the composed flight controller). Two parts are deliberately left out:
//  - aeromanip/policy/mlp_format.hpp, the weight-file loader (init time only; it uses <fstream>,
//    std::string and std::vector, which firmware without a file system does not want);
//  - aeromanip/sim/, the plant: a flight stack never links the simulation.

#include "aeromanip/control/allocation.hpp"
#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/euler_torque_map.hpp"
#include "aeromanip/control/indi.hpp"
#include "aeromanip/control/inner_loop.hpp"
#include "aeromanip/control/inner_loop_tuning.hpp"
#include "aeromanip/control/mellinger.hpp"
#include "aeromanip/control/motor_model.hpp"
#include "aeromanip/control/pid.hpp"
#include "aeromanip/core/config.hpp"
#include "aeromanip/filters/delay_line.hpp"
#include "aeromanip/filters/differentiator.hpp"
#include "aeromanip/filters/low_pass.hpp"
#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/geometry/rotation.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/geometry/symmetric_eigen.hpp"
#include "aeromanip/kinematics/arm_model.hpp"
#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/kinematics/inertia.hpp"
#include "aeromanip/kinematics/platform.hpp"
#include "aeromanip/pipeline/flight_controller.hpp"
#include "aeromanip/pipeline/goal_motion.hpp"
#include "aeromanip/pipeline/goal_trim.hpp"
#include "aeromanip/pipeline/heading_frame.hpp"
#include "aeromanip/pipeline/measurement.hpp"
#include "aeromanip/pipeline/px4_setpoints.hpp"
#include "aeromanip/policy/action.hpp"
#include "aeromanip/policy/mlp.hpp"
#include "aeromanip/policy/observation.hpp"
#include "aeromanip/policy/reward.hpp"
