# Who renders what: the nodes' pure parts (owners, LRU residency, schedules, messages and their
# transport, the virtual shared memory, simulated time). No OpenCL.
add_library(fracvol_distrib STATIC owner.cpp lru_slots.cpp traffic.cpp scheduler.cpp sim_clock.cpp work_cost.cpp
            transport.cpp vsm.cpp)
target_include_directories(fracvol_distrib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fracvol_distrib PUBLIC fracvol_topology)
target_compile_options(fracvol_distrib PRIVATE ${FRACVOL_WARNINGS})
