cmake_minimum_required(VERSION 3.20)
project(fabsim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FABSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FABSIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FABSIM_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(FABSIM_BUILD_PYTHON "Build the Python module (python/, docs/python.md) when pybind11 and Python 3 are found" ON)
option(FABSIM_LIBFUZZER "Build the libFuzzer target for the scene reader (clang; tests/fuzz)" OFF)

find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_library(OPENVDB_LIBRARY openvdb REQUIRED)
find_path(OPENVDB_INCLUDE_DIR openvdb/openvdb.h REQUIRED)
find_library(IMATH_LIBRARY Imath REQUIRED) # OpenVDB's half type
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3) # ocean/ only (libfftw3-dev)

# The Python module links the libraries into a shared object, so they are built position
# independent (they are found before any library is declared, so every target gets the flag).
if(FABSIM_BUILD_PYTHON)
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG QUIET)
  if(Python3_FOUND AND pybind11_FOUND)
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  else()
    message(STATUS "fabsim: no Python module (needs python3-dev and pybind11-dev)")
    set(FABSIM_BUILD_PYTHON OFF)
  endif()
endif()

add_library(fabsim_warnings INTERFACE)
target_compile_options(fabsim_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(FABSIM_SANITIZE)
  target_compile_options(fabsim_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                   -fno-sanitize-recover=undefined)
  target_link_options(fabsim_warnings INTERFACE -fsanitize=address,undefined)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang") # a known false alarm in TBB's headers (the file says which)
    target_compile_options(fabsim_warnings INTERFACE
                           -fsanitize-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/sanitizer-ignorelist.txt)
  endif()
endif()
if(FABSIM_LIBFUZZER)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FABSIM_LIBFUZZER needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage instrumentation everywhere; the fuzz target links libFuzzer's main.
  target_compile_options(fabsim_warnings INTERFACE -fsanitize=fuzzer-no-link)
endif()

# One folder = one module = one library target. Dependencies point one way:
# core <- fab, io <- solver <- scene <- cli, python.
add_library(fabsim_core
  src/fabsim/core/Allocator.cc
  src/fabsim/core/MacGrid.cc
  src/fabsim/core/Motion.cc
  src/fabsim/core/Particles.cc
  src/fabsim/core/Shape.cc)
target_include_directories(fabsim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(fabsim_core PUBLIC TBB::tbb PRIVATE fabsim_warnings)

add_library(fabsim_fab
  src/fabsim/fab/Fab.cc
  src/fabsim/fab/FabBand.cc
  src/fabsim/fab/FabShape.cc
  src/fabsim/fab/MaterialVelocity.cc
  src/fabsim/fab/SampledVelocity.cc
  src/fabsim/fab/ShapeSequence.cc)
target_link_libraries(fabsim_fab PUBLIC fabsim_core PRIVATE fabsim_warnings)
# A band's plane values are computed in two places (FabBand::planeValue, FabBand::readRow) that must
# round alike: no fused multiply-adds in one and not the other, whatever -march a build adds.
set_source_files_properties(src/fabsim/fab/FabBand.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# Waves and oceans; implements the fab interfaces (docs/ocean.md). The only place with FFTW.
add_library(fabsim_ocean
  src/fabsim/ocean/DepthLayers.cc
  src/fabsim/ocean/EvaluationTimer.cc
  src/fabsim/ocean/InverseLattice.cc
  src/fabsim/ocean/OceanMap.cc
  src/fabsim/ocean/OceanTiles.cc
  src/fabsim/ocean/SpectralOcean.cc
  src/fabsim/ocean/Spectrum.cc
  src/fabsim/ocean/WaveTrain.cc
  src/fabsim/ocean/WaveFab.cc)
target_link_libraries(fabsim_ocean PUBLIC fabsim_core fabsim_fab PRIVATE PkgConfig::FFTW3 fabsim_warnings)

add_library(fabsim_solver
  src/fabsim/solver/Advection.cc
  src/fabsim/solver/Boundary.cc
  src/fabsim/solver/DensityCorrection.cc
  src/fabsim/solver/Extrapolation.cc
  src/fabsim/solver/Forces.cc
  src/fabsim/solver/LiquidSurface.cc
  src/fabsim/solver/SurfaceCurvature.cc
  src/fabsim/solver/Mic0.cc
  src/fabsim/solver/Multigrid.cc
  src/fabsim/solver/OutputSurface.cc
  src/fabsim/solver/PressureSolver.cc
  src/fabsim/solver/Projection.cc
  src/fabsim/solver/Reseeding.cc
  src/fabsim/solver/Seeding.cc
  src/fabsim/solver/Separation.cc
  src/fabsim/solver/Simulation.cc
  src/fabsim/solver/Transfer.cc)
target_link_libraries(fabsim_solver PUBLIC fabsim_core fabsim_fab fabsim_io PRIVATE fabsim_warnings)

# OpenVDB stays inside io/Vdb*.cc: nothing else includes its headers.
add_library(fabsim_io
  src/fabsim/io/AtomicFile.cc
  src/fabsim/io/MeshIo.cc
  src/fabsim/io/ParticleAttributes.cc
  src/fabsim/io/Ply.cc
  src/fabsim/io/Png.cc
  src/fabsim/io/Preview.cc
  src/fabsim/io/VdbLevelSet.cc
  src/fabsim/io/VdbPoints.cc
  src/fabsim/io/VdbVectorGrid.cc)
target_link_libraries(fabsim_io PUBLIC fabsim_core PRIVATE ${OPENVDB_LIBRARY} ${IMATH_LIBRARY} PNG::PNG fabsim_warnings)
target_include_directories(fabsim_io SYSTEM PRIVATE ${OPENVDB_INCLUDE_DIR})

add_library(fabsim_scene
  src/fabsim/scene/Checkpoint.cc
  src/fabsim/scene/FolderPreviews.cc
  src/fabsim/scene/FrameFiles.cc
  src/fabsim/scene/JsonReader.cc
  src/fabsim/scene/MaterialReader.cc
  src/fabsim/scene/OceanReader.cc
  src/fabsim/scene/OutputFolder.cc
  src/fabsim/scene/Runner.cc
  src/fabsim/scene/SceneCheck.cc
  src/fabsim/scene/Scene.cc
  src/fabsim/scene/ShapeReader.cc)
target_link_libraries(fabsim_scene PUBLIC fabsim_solver fabsim_io fabsim_ocean nlohmann_json::nlohmann_json PRIVATE fabsim_warnings)

add_executable(fabsim cli/main.cc cli/Checks.cc cli/Flags.cc cli/OceanCommand.cc cli/PreviewCommand.cc cli/RunCommand.cc cli/ValidateCommand.cc)
target_link_libraries(fabsim PRIVATE fabsim_scene CLI11::CLI11 fabsim_warnings)
target_compile_definitions(fabsim PRIVATE FABSIM_VERSION="${PROJECT_VERSION}")

if(FABSIM_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(FABSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# After the tests: the module's pytest suite is a CTest test.
if(FABSIM_BUILD_PYTHON)
  add_subdirectory(python)
endif()
