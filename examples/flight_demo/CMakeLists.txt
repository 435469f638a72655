find_package(CLI11 CONFIG QUIET)
find_package(nlohmann_json 3 QUIET)
if(NOT CLI11_FOUND OR NOT nlohmann_json_FOUND)
  message(STATUS "flight_demo: CLI11 or nlohmann-json not found (libcli11-dev, nlohmann-json3-dev), skipped")
  return()
endif()
add_executable(flight_demo main.cpp)
target_link_libraries(flight_demo PRIVATE aeromanip aeromanip_warnings CLI11::CLI11
                                          nlohmann_json::nlohmann_json)
