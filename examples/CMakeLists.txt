# Thin example and benchmark apps, one folder each; a folder is added when it has a CMakeLists.txt.
# Optional dependencies (Google Benchmark, MuJoCo, libtorch, ONNX) are found inside each app's
# folder, and an app whose dependency is missing is skipped with a message.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
file(GLOB app_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS app_dirs)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
