# The composed flight controller: unit behaviour (rates, holds, arming, failsafe, setpoints).
aeromanip_add_test(test_pipeline test_flight_controller.cpp LABELS pipeline)
