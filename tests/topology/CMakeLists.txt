add_executable(topology_test
  amp_test.cpp
  generators_test.cpp
  graph_test.cpp
  metrics_test.cpp
  paper_tables_test.cpp
  routing_test.cpp
)
target_link_libraries(topology_test PRIVATE fracvol_topology GTest::gtest_main)
target_compile_options(topology_test PRIVATE ${FRACVOL_WARNINGS})
include(GoogleTest)
gtest_discover_tests(topology_test PROPERTIES LABELS cpu)
