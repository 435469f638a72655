#pragma once
// Umbrella header: everything a flight stack needs (geometry, kinematics, filters, control,
// policy). The simulation (aeromanip/sim/) is not included: a flight stack never links the plant.

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/geometry/rotation.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/kinematics/arm_model.hpp"
#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/kinematics/platform.hpp"
