# The composed flight controller: unit behaviour (rates, holds, arming, failsafe, setpoints) and
# what the policy is given beyond the paper (goal trim, heading frame, calibrated arm).
aeromanip_add_test(test_pipeline test_flight_controller.cpp test_policy_frame.cpp LABELS pipeline)
