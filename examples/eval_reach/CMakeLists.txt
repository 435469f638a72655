# eval_reach: deterministic evaluation of a reach policy in the deployed loop (docs/learning.md).
find_package(Threads REQUIRED)
add_executable(eval_reach main.cpp)
target_link_libraries(eval_reach PRIVATE aeromanip aeromanip_warnings aeromanip_app_deps
                                         Threads::Threads)
