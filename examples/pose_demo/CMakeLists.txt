add_executable(pose_demo main.cpp)
target_link_libraries(pose_demo PRIVATE aeromanip aeromanip_warnings)
