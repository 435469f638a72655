# Checks shared by the apps' ctest smoke scripts (included with
# include(${CMAKE_CURRENT_LIST_DIR}/../smoke_checks.cmake) from examples/<app>/).

# smoke_run(NAME <what> COMMAND <cmd...>): run a command; fail with its output unless it exits 0.
# The output is left in SMOKE_OUT.
function(smoke_run)
  cmake_parse_arguments(S "" "NAME" "COMMAND" ${ARGN})
  execute_process(COMMAND ${S_COMMAND} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${S_NAME} exited with ${rc}\n${out}${err}")
  endif()
  set(SMOKE_OUT "${out}" PARENT_SCOPE)
endfunction()

# smoke_require_results(<json text> <count> <key...>): the JSON's "results" array has <count>
# entries (at least one when <count> is 0) and each of them has every key.
function(smoke_require_results json count)
  string(JSON n LENGTH "${json}" results)
  if((count EQUAL 0 AND n LESS 1) OR (NOT count EQUAL 0 AND NOT n EQUAL count))
    message(FATAL_ERROR "the JSON has ${n} results, expected ${count}\n${json}")
  endif()
  math(EXPR last "${n} - 1")
  foreach(i RANGE ${last})
    foreach(key IN LISTS ARGN)
      string(JSON v ERROR_VARIABLE e GET "${json}" results ${i} ${key})
      if(e)
        message(FATAL_ERROR "results[${i}] has no ${key}: ${e}")
      endif()
    endforeach()
  endforeach()
endfunction()

# smoke_require_lines(<file> <count>): the text file has exactly <count> lines.
function(smoke_require_lines file count)
  file(STRINGS ${file} lines)
  list(LENGTH lines n)
  if(NOT n EQUAL count)
    message(FATAL_ERROR "${file} has ${n} lines, expected ${count}")
  endif()
endfunction()
