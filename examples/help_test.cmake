# ctest case apps:help:<app>: `<app> --help` exits with status 0 and prints CLI11's usage line.
#   cmake -DAPP=<executable> -P help_test.cmake
execute_process(COMMAND ${APP} --help RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${APP} --help exited with ${rc}\n${out}${err}")
endif()
if(NOT out MATCHES "Usage: " OR NOT out MATCHES "--help")
  message(FATAL_ERROR "${APP} --help printed no usage\n${out}${err}")
endif()
