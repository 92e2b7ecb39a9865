find_package(GTest REQUIRED)
include(GoogleTest)

add_library(fabsim_test_support INTERFACE)
target_include_directories(fabsim_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(fabsim_test_support INTERFACE FABSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

function(fabsim_test name libs)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ${libs} fabsim_test_support GTest::gtest_main fabsim_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

fabsim_test(test_core fabsim_solver core/TestShape.cc core/TestMotion.cc core/TestParticles.cc core/TestAllocator.cc core/TestSinCos.cc)
fabsim_test(test_solver fabsim_solver solver/TestSimulation.cc solver/TestTransfer.cc solver/TestProjection.cc solver/TestMultigrid.cc solver/TestSurface.cc
            solver/TestSmallWaves.cc)
fabsim_test(test_io fabsim_io io/TestIo.cc io/TestOrientation.cc io/TestPreview.cc)
fabsim_test(test_fab fabsim_scene fab/TestFab.cc fab/TestFabBand.cc fab/TestFabFlux.cc fab/TestFabWindows.cc fab/TestShapeSequence.cc fab/TestMaterialVelocity.cc)
fabsim_test(test_ocean "fabsim_ocean;fabsim_solver" ocean/TestWaveTrain.cc ocean/TestWaveWindow.cc ocean/TestInverseLattice.cc)
fabsim_test(test_spectral_ocean fabsim_ocean ocean/TestSpectrum.cc ocean/TestSpectralOcean.cc ocean/TestOceanTiles.cc
            ocean/TestEvaluationTimer.cc)
fabsim_test(test_scene fabsim_scene scene/TestSceneFile.cc scene/TestOceanScene.cc scene/TestRunner.cc scene/TestCheckpoint.cc scene/TestOutputSurface.cc
            scene/TestSceneCheck.cc)

# The command line end to end: bad flags, bad scenes, and a clean stop on SIGINT.
add_test(NAME cli.end_to_end COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh $<TARGET_FILE:fabsim> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.end_to_end PROPERTIES TIMEOUT 300)

# The scene reader under malformed input (tests/fuzz/SceneFuzz.h): a seeded mutation test in the
# suite, and a libFuzzer target for clang builds (-DFABSIM_LIBFUZZER=ON, docs/testing.md).
add_library(fabsim_scene_fuzz STATIC fuzz/SceneFuzz.cc)
target_link_libraries(fabsim_scene_fuzz PUBLIC fabsim_scene PRIVATE fabsim_warnings)
fabsim_test(test_scene_fuzz fabsim_scene_fuzz fuzz/TestSceneFuzz.cc)
if(FABSIM_LIBFUZZER)
  add_executable(fabsim_fuzz_scene fuzz/FuzzSceneReader.cc)
  target_link_libraries(fabsim_fuzz_scene PRIVATE fabsim_scene_fuzz fabsim_warnings)
  target_compile_definitions(fabsim_fuzz_scene PRIVATE FABSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_options(fabsim_fuzz_scene PRIVATE -fsanitize=fuzzer)
endif()
