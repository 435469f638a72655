# Firmware port: the float control path behind one step function (firmware_step.cpp), replayed
# on a recorded closed-loop trace by the host and by a Cortex-M7 image in QEMU (docs/firmware.md).
# The host firmware_tu.cpp check lives in tests/CMakeLists.txt.

# Flags that make the host build of firmware_step.cpp comparable to the target build: no FMA
# contraction, Eigen's scalar path (the Cortex-M7 has no SIMD unit Eigen uses) and the MLP panel
# width of a 128-bit target, so both sides run the same float operations in the same order.
# EIGEN_DONT_VECTORIZE changes Eigen's object layout: every TU of these executables uses it.
set(fw_compare_defs EIGEN_DONT_VECTORIZE AEROMANIP_MLP_PANEL_BYTES=128 NDEBUG)
set(fw_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(fw_paper_amlp ${PROJECT_SOURCE_DIR}/tests/data/policy/paper_f32.amlp)
set(fw_paper_header ${fw_gen_dir}/paper_policy_f32.hpp)
set(fw_trace ${PROJECT_SOURCE_DIR}/tests/data/firmware/hover_step.trace)

add_executable(firmware_export_header export_actor_header.cpp)
target_link_libraries(firmware_export_header PRIVATE aeromanip aeromanip_warnings)
add_custom_command(OUTPUT ${fw_paper_header}
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${fw_gen_dir}
                   COMMAND firmware_export_header ${fw_paper_amlp} ${fw_paper_header} paper_policy_f32
                   DEPENDS firmware_export_header ${fw_paper_amlp}
                   COMMENT "Exporting the paper-size actor to a C++ header")
add_custom_target(firmware_paper_header DEPENDS ${fw_paper_header})

foreach(actor small paper)
  add_library(firmware_step_host_${actor} STATIC firmware_step.cpp)
  target_link_libraries(firmware_step_host_${actor} PUBLIC aeromanip PRIVATE aeromanip_warnings)
  target_compile_definitions(firmware_step_host_${actor} PUBLIC ${fw_compare_defs})
  target_compile_options(firmware_step_host_${actor} PRIVATE -ffp-contract=off -fno-exceptions
                         -fno-rtti)
  add_executable(firmware_replay_host_${actor} replay_host.cpp)
  target_link_libraries(firmware_replay_host_${actor} PRIVATE firmware_step_host_${actor}
                        aeromanip_warnings)
endforeach()
target_compile_definitions(firmware_step_host_paper PRIVATE AEROMANIP_FW_PAPER_ACTOR)
target_include_directories(firmware_step_host_paper PRIVATE ${fw_gen_dir})
add_dependencies(firmware_step_host_paper firmware_paper_header)

# The trace generator (host simulation flown by firmware_step): regenerate the committed trace
# with `build/default/tests/firmware/firmware_make_trace tests/data/firmware/hover_step.trace`.
add_executable(firmware_make_trace make_trace.cpp)
target_link_libraries(firmware_make_trace PRIVATE firmware_step_host_small aeromanip_warnings)
add_test(NAME firmware:trace_flight_settles
         COMMAND firmware_make_trace ${CMAKE_CURRENT_BINARY_DIR}/hover_step.trace)
set_tests_properties(firmware:trace_flight_settles PROPERTIES LABELS "firmware" TIMEOUT 120)

# ---- Cortex-M7 image (Debian gcc-arm-none-eabi + newlib, QEMU mps2-an500) ---------------------
find_program(AEROMANIP_ARM_CXX arm-none-eabi-g++)
find_program(AEROMANIP_ARM_NM arm-none-eabi-nm)
find_program(AEROMANIP_ARM_SIZE arm-none-eabi-size)
find_program(AEROMANIP_QEMU_ARM qemu-system-arm)
if(NOT AEROMANIP_ARM_CXX OR NOT AEROMANIP_ARM_NM OR NOT AEROMANIP_ARM_SIZE OR
   NOT AEROMANIP_QEMU_ARM)
  message(STATUS "firmware: arm-none-eabi-g++ or qemu-system-arm not found, the Cortex-M7 "
                 "image and its QEMU replay are skipped")
  return()
endif()
message(STATUS "firmware: Cortex-M7 image with ${AEROMANIP_ARM_CXX}, replay in ${AEROMANIP_QEMU_ARM}")

get_target_property(fw_eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
set(fw_arm_arch -mcpu=cortex-m7 -mfpu=fpv5-sp-d16 -mfloat-abi=hard -mthumb)
set(fw_arm_flags ${fw_arm_arch} -O2 -std=c++17 -ffunction-sections -fdata-sections -fno-exceptions
                 -fno-rtti -fno-threadsafe-statics -ffp-contract=off -DNDEBUG
                 -Wall -Wextra -Wdouble-promotion -I${PROJECT_SOURCE_DIR}/include -I${fw_gen_dir})
foreach(dir IN LISTS fw_eigen_inc)
  list(APPEND fw_arm_flags -isystem ${dir})
endforeach()
set(fw_arm_dir ${CMAKE_CURRENT_BINARY_DIR}/cortex_m7)
file(MAKE_DIRECTORY ${fw_arm_dir})

# fw_arm_compile(<object name> <source> [extra flags...])
function(fw_arm_compile name src)
  set(obj ${fw_arm_dir}/${name}.o)
  add_custom_command(OUTPUT ${obj}
                     COMMAND ${AEROMANIP_ARM_CXX} ${fw_arm_flags} ${ARGN} -MD -MF ${obj}.d -c
                             ${CMAKE_CURRENT_SOURCE_DIR}/${src} -o ${obj}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${src}
                     DEPFILE ${obj}.d
                     COMMENT "Cross-compiling ${src} for the Cortex-M7 (${name})" VERBATIM)
endfunction()
fw_arm_compile(startup cortex_m7/startup.cpp)
fw_arm_compile(harness cortex_m7/harness_main.cpp)
fw_arm_compile(firmware_step_small firmware_step.cpp)
fw_arm_compile(firmware_step_paper firmware_step.cpp -DAEROMANIP_FW_PAPER_ACTOR)
add_custom_command(OUTPUT ${fw_arm_dir}/firmware_step_paper.o DEPENDS ${fw_paper_header} APPEND)

set(fw_ld ${CMAKE_CURRENT_SOURCE_DIR}/cortex_m7/mps2_an500.ld)
set(fw_images "")
foreach(actor small paper)
  set(elf ${fw_arm_dir}/firmware_${actor}.elf)
  # No start files and no syscall stubs: a heap or stdio reference anywhere fails this link.
  add_custom_command(OUTPUT ${elf}
                     COMMAND ${AEROMANIP_ARM_CXX} ${fw_arm_arch} -nostartfiles -T ${fw_ld}
                             -Wl,--gc-sections -Wl,-Map=${elf}.map ${fw_arm_dir}/startup.o
                             ${fw_arm_dir}/harness.o ${fw_arm_dir}/firmware_step_${actor}.o -o ${elf}
                     DEPENDS ${fw_arm_dir}/startup.o ${fw_arm_dir}/harness.o
                             ${fw_arm_dir}/firmware_step_${actor}.o ${fw_ld}
                     COMMENT "Linking the Cortex-M7 image (${actor} actor)" VERBATIM)
  list(APPEND fw_images ${elf})
endforeach()
add_custom_target(firmware_images ALL DEPENDS ${fw_images})

add_test(NAME firmware:arm_no_heap_no_throw
         COMMAND ${CMAKE_COMMAND} -DNM=${AEROMANIP_ARM_NM}
                 "-DOBJECTS=${fw_arm_dir}/firmware_step_small.o;${fw_arm_dir}/firmware_step_paper.o"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake)
set_tests_properties(firmware:arm_no_heap_no_throw PROPERTIES LABELS "firmware")

foreach(actor small paper)
  add_test(NAME firmware:qemu_replay_${actor}
           COMMAND ${CMAKE_COMMAND} -DQEMU=${AEROMANIP_QEMU_ARM} -DNM=${AEROMANIP_ARM_NM}
                   -DSIZE=${AEROMANIP_ARM_SIZE} -DIMAGE=${fw_arm_dir}/firmware_${actor}.elf
                   -DTRACE=${fw_trace} -DHOST=$<TARGET_FILE:firmware_replay_host_${actor}>
                   -DOUT=${fw_arm_dir}/commands_${actor}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cortex_m7/run_qemu.cmake)
  set_tests_properties(firmware:qemu_replay_${actor} PROPERTIES LABELS "firmware" TIMEOUT 300)
endforeach()
