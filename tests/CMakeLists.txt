find_package(GTest REQUIRED)
include(GoogleTest)

add_library(fabsim_test_support INTERFACE)
target_include_directories(fabsim_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)

function(fabsim_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ${FABSIM_TEST_LIBS} fabsim_test_support GTest::gtest_main fabsim_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

set(FABSIM_TEST_LIBS fabsim_solver)
fabsim_test(test_core core/TestShape.cc core/TestMotion.cc core/TestParticles.cc)
fabsim_test(test_solver solver/TestTransfer.cc solver/TestProjection.cc solver/TestSurface.cc)
