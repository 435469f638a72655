# Runs a Cortex-M7 image in QEMU (mps2-an500) on a recorded trace and compares its commands with
# the host replay of the same source; prints flash/RAM use and instruction counts.
#   cmake -DQEMU=.. -DNM=.. -DSIZE=.. -DIMAGE=x.elf -DTRACE=t.trace -DHOST=replay -DOUT=prefix
#         -P run_qemu.cmake
foreach(v QEMU NM SIZE IMAGE TRACE HOST OUT)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_qemu.cmake: ${v} not given")
  endif()
endforeach()

# 1. Nothing in the image allocates, throws or uses stdio (the harness talks semihosting).
execute_process(COMMAND ${NM} -C ${IMAGE} OUTPUT_VARIABLE syms RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "nm failed on ${IMAGE}")
endif()
foreach(sym malloc _malloc_r _sbrk "operator new" __cxa_throw __cxa_allocate_exception printf
            puts fwrite _write _read abort)
  if(syms MATCHES "[ \t]${sym}[\n(]")
    message(FATAL_ERROR "${IMAGE} contains '${sym}'")
  endif()
endforeach()

# 2. Flash = everything loaded from the code memory; RAM = data + bss (+ the stack high-water mark
#    measured below).
execute_process(COMMAND ${SIZE} -A ${IMAGE} OUTPUT_VARIABLE size_out)
set(flash 0)
set(ram 0)
set(text 0)
set(rodata 0)
string(REGEX MATCHALL "\n\\.[a-zA-Z_.]+ +[0-9]+" rows "${size_out}")
foreach(row IN LISTS rows)
  string(REGEX MATCH "\\.[a-zA-Z_.]+" name "${row}")
  string(REGEX MATCH "[0-9]+$" bytes "${row}")
  if(name MATCHES "^\\.(isr_vector|text|rodata|ARM\\.exidx|ARM\\.extab|init_array)$")
    math(EXPR flash "${flash} + ${bytes}")
  endif()
  if(name STREQUAL ".text" OR name STREQUAL ".isr_vector")
    math(EXPR text "${text} + ${bytes}")
  elseif(name STREQUAL ".rodata")
    set(rodata ${bytes})
  elseif(name STREQUAL ".data")
    math(EXPR flash "${flash} + ${bytes}")
    math(EXPR ram "${ram} + ${bytes}")
  elseif(name STREQUAL ".bss")
    math(EXPR ram "${ram} + ${bytes}")
  endif()
endforeach()

# 3. The run: -icount shift=0 makes the virtual clock advance 1 ns per instruction (deterministic,
#    and what the harness' SysTick counts); bounded by a timeout.
execute_process(COMMAND ${QEMU} -M mps2-an500 -nographic -monitor none -serial none
                        -icount shift=0 -kernel ${IMAGE}
                        -semihosting-config enable=on,target=native,arg=image,arg=${TRACE},arg=${OUT}_qemu.txt
                OUTPUT_VARIABLE qemu_out ERROR_VARIABLE qemu_out RESULT_VARIABLE rc TIMEOUT 240)
message(STATUS "qemu output:\n${qemu_out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the image failed in QEMU (exit ${rc})")
endif()

function(fw_value key var)
  string(REGEX MATCH "fw: ${key} ([0-9]+)" m "${qemu_out}")
  if(NOT m)
    message(FATAL_ERROR "qemu output lacks '${key}'")
  endif()
  set(${var} ${CMAKE_MATCH_1} PARENT_SCOPE)
endfunction()
fw_value("calibration loop instructions" cal_insn)
fw_value("calibration loop systick counts" cal_counts)
fw_value("policy ticks" n_policy)
fw_value("policy tick systick counts sum" s_policy)
fw_value("policy tick systick counts max" m_policy)
fw_value("inner ticks" n_inner)
fw_value("inner tick systick counts sum" s_inner)
fw_value("inner tick systick counts max" m_inner)
fw_value("policy only calls" n_only)
fw_value("policy only systick counts sum" s_only)
fw_value("stack high water bytes" stack)
if(cal_counts EQUAL 0)
  message(FATAL_ERROR "SysTick did not count: was QEMU run with -icount?")
endif()
math(EXPR ram_total "${ram} + ${stack}")
math(EXPR i_policy "${s_policy} * ${cal_insn} / ${cal_counts} / ${n_policy}")
math(EXPR i_policy_max "${m_policy} * ${cal_insn} / ${cal_counts}")
math(EXPR i_inner "${s_inner} * ${cal_insn} / ${cal_counts} / ${n_inner}")
math(EXPR i_inner_max "${m_inner} * ${cal_insn} / ${cal_counts}")
math(EXPR i_only "${s_only} * ${cal_insn} / ${cal_counts} / ${n_only}")
math(EXPR resolution "${cal_insn} / ${cal_counts}")
message(STATUS "firmware image ${IMAGE}:\n"
  "  flash ${flash} B (text ${text} B, rodata ${rodata} B, the rest vectors/init/data load)\n"
  "  RAM ${ram_total} B (data + bss ${ram} B, stack high-water ${stack} B)\n"
  "  instructions per 300 Hz tick without the policy: mean ${i_inner}, max ${i_inner_max}\n"
  "  instructions per tick with the policy step: mean ${i_policy}, max ${i_policy_max}\n"
  "  instructions per policy step (observation + actor): mean ${i_only}\n"
  "  (SysTick resolution ${resolution} instructions)")

# 4. Same commands as the host replay of the same source, within the bound of replay_host.cpp.
execute_process(COMMAND ${HOST} ${TRACE} ${OUT}_host.txt --compare ${OUT}_qemu.txt
                OUTPUT_VARIABLE cmp_out ERROR_VARIABLE cmp_err RESULT_VARIABLE rc TIMEOUT 120)
message(STATUS "${cmp_out}${cmp_err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the image's commands differ from the host replay")
endif()
