# GoogleTest suites, one executable per test file, labelled by folder (unit, validation,
# regression). Tests read reference data from ../shared/reference (WETSEP_SHARED_DIR) and fall back
# to tests/data/ for files copied there with their headers.
find_package(GTest REQUIRED)
include(GoogleTest)

find_program(WETSEP_XVFB Xvfb)

# The wetsep layers a test's file and the support headers it includes name in their
# #include "wetsep/..." lines: what it links (each with the layers below it).
function(wetsep_test_layers src out)
  set(files ${src})
  file(STRINGS ${src} local REGEX "^#include \"support/")
  foreach(line ${local})
    string(REGEX REPLACE "^#include \"(support/[^\"]+)\".*" "\\1" h "${line}")
    list(APPEND files ${CMAKE_CURRENT_SOURCE_DIR}/${h})
  endforeach()
  set(layers "")
  foreach(f ${files})
    file(STRINGS ${f} lines REGEX "^#include \"wetsep/")
    foreach(line ${lines})
      string(REGEX REPLACE "^#include \"(wetsep/[^\"]+)\".*" "\\1" inc "${line}")
      wetsep_layer_of_include(${inc} layer)
      list(APPEND layers ${layer})
    endforeach()
  endforeach()
  list(REMOVE_DUPLICATES layers)
  # (An include added to the test configures again, so that it links what it includes.)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${files})
  set(${out} ${layers} PARENT_SCOPE)
endfunction()

function(wetsep_add_tests label)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${label}/test_*.cpp)
  foreach(src ${sources})
    get_filename_component(stem ${src} NAME_WE)
    set(target ${label}_${stem})
    # Pictures need an X server: the command line starts Xvfb (scripts/setup installs it).
    if(stem MATCHES "^test_render" AND NOT WETSEP_XVFB)
      continue()
    endif()
    add_executable(${target} ${src})
    # The layers it includes, and no other (the command line's tests run the binary).
    wetsep_test_layers(${src} lib)
    target_link_libraries(${target} PRIVATE ${lib} GTest::gtest GTest::gtest_main)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${target} PRIVATE
      WETSEP_SHARED_DIR="${WETSEP_SHARED_DIR}"
      WETSEP_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
      WETSEP_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
      WETSEP_CLI="$<TARGET_FILE:wetsep_cli>"
      WETSEP_MPIEXEC="${MPIEXEC_EXECUTABLE}")
    if(stem MATCHES "^test_(cli|render|dem_parts|fluid_parts|coupled_parts)")
      add_dependencies(${target} wetsep_cli)
    endif()
    gtest_discover_tests(${target} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endforeach()
endfunction()

wetsep_add_tests(unit)
wetsep_add_tests(validation)
wetsep_add_tests(regression)

# Tests of runs across processes (tests/mpi): each file one program with its own main (it
# initialises MPI), run without a launcher and under mpirun on 3 ranks, more than this machine's
# cores (--oversubscribe); as root, Open MPI asks for consent through its environment.
set(mpi_env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1)
file(GLOB mpi_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_*.cpp)
foreach(src ${mpi_sources})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "^test_" "" name ${stem})
  set(target mpi_${stem})
  add_executable(${target} ${src})
  wetsep_test_layers(${src} lib)
  target_link_libraries(${target} PRIVATE ${lib} GTest::gtest)
  add_test(NAME Mpi.${name}.OneRank COMMAND ${target})
  add_test(NAME Mpi.${name}.ThreeRanks
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 3 --oversubscribe
                   $<TARGET_FILE:${target}>)
  set_tests_properties(Mpi.${name}.OneRank Mpi.${name}.ThreeRanks PROPERTIES LABELS mpi
                       ENVIRONMENT "${mpi_env}" TIMEOUT 120)
endforeach()
add_test(NAME Mpi.ranks.AnAbortOnOneRankStopsThemAll
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/abort_check.sh ${MPIEXEC_EXECUTABLE}
                 $<TARGET_FILE:mpi_test_ranks>)
add_test(NAME Mpi.cli.ValidateSplitsOverTheRanksAndErrorsStopThemAll
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/cli_check.sh ${MPIEXEC_EXECUTABLE}
                 $<TARGET_FILE:wetsep_cli> ${CMAKE_SOURCE_DIR})
add_test(NAME Mpi.runs.SignalsCheckpointAllRanksAndAKilledJobRestarts
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/runs_check.sh ${MPIEXEC_EXECUTABLE}
                 $<TARGET_FILE:wetsep_cli> ${CMAKE_SOURCE_DIR})
set_tests_properties(Mpi.ranks.AnAbortOnOneRankStopsThemAll
                     Mpi.cli.ValidateSplitsOverTheRanksAndErrorsStopThemAll
                     Mpi.runs.SignalsCheckpointAllRanksAndAKilledJobRestarts
                     PROPERTIES LABELS mpi ENVIRONMENT "${mpi_env}" TIMEOUT 300)

# The paper's separation cases S1 and S2 at the CI resolution (`--profile coarse`): the two runs
# are fixtures that start first and run at once (one thread each), the restart continues a copy
# of S1 from its midway checkpoint, and separation_checks.cpp reads what they wrote.
set(separation_dir ${CMAKE_CURRENT_BINARY_DIR}/separation_runs)
foreach(c s1 s2)
  string(TOUPPER ${c} C)
  add_test(NAME Separation.Run${C}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/regression/separation_run.sh
                   $<TARGET_FILE:wetsep_cli> ${CMAKE_SOURCE_DIR}/cases/${c}_separation.toml
                   ${separation_dir}/${c})
  set_tests_properties(Separation.Run${C} PROPERTIES LABELS regression TIMEOUT 1800 COST 10000
                       FIXTURES_SETUP "separation_${c};separation")
endforeach()
add_test(NAME Separation.RestartS1
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/regression/separation_restart.sh
                 $<TARGET_FILE:wetsep_cli> ${CMAKE_SOURCE_DIR}/cases/s1_separation.toml
                 ${separation_dir}/s1 ${separation_dir}/s1_restart)
set_tests_properties(Separation.RestartS1 PROPERTIES LABELS regression TIMEOUT 1200 COST 5000
                     FIXTURES_REQUIRED separation_s1 FIXTURES_SETUP separation)
if(WETSEP_XVFB)
  add_test(NAME Separation.PicturesS1
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/regression/separation_pictures.sh
                   $<TARGET_FILE:wetsep_cli> ${separation_dir})
  set_tests_properties(Separation.PicturesS1 PROPERTIES LABELS regression TIMEOUT 300
                       FIXTURES_REQUIRED "separation_s1;separation_s2")
endif()
add_executable(regression_separation_checks regression/separation_checks.cpp)
wetsep_test_layers(${CMAKE_CURRENT_SOURCE_DIR}/regression/separation_checks.cpp lib)
target_link_libraries(regression_separation_checks PRIVATE ${lib} GTest::gtest GTest::gtest_main)
target_include_directories(regression_separation_checks PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(regression_separation_checks PRIVATE
  WETSEP_SEPARATION_DIR="${separation_dir}" WETSEP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(regression_separation_checks DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS regression
             FIXTURES_REQUIRED separation)

# The rotating drum with lifters at the CI resolution: one run (a fixture, one thread) and the
# checks of drum_checks.cpp on what it wrote.
set(drum_dir ${CMAKE_CURRENT_BINARY_DIR}/drum_run)
add_test(NAME Drum.RunCoarse
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/regression/drum_run.sh $<TARGET_FILE:wetsep_cli>
                 ${CMAKE_SOURCE_DIR}/cases/drum_separation.toml ${drum_dir}
                 $<IF:$<BOOL:${WETSEP_XVFB}>,plots,no-plots>)
set_tests_properties(Drum.RunCoarse PROPERTIES LABELS regression TIMEOUT 1200 COST 8000
                     FIXTURES_SETUP drum)
add_executable(regression_drum_checks regression/drum_checks.cpp)
target_link_libraries(regression_drum_checks PRIVATE GTest::gtest GTest::gtest_main)
target_compile_definitions(regression_drum_checks PRIVATE WETSEP_DRUM_DIR="${drum_dir}"
                           WETSEP_DRUM_MIN_PURITY=0.9
                           WETSEP_DRUM_PLOTS=$<IF:$<BOOL:${WETSEP_XVFB}>,1,0>)
gtest_discover_tests(regression_drum_checks DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS regression FIXTURES_REQUIRED drum)

# ParaView opens the output as it is: registered where pvbatch, ParaView's Python modules and
# Xvfb are installed (Debian's ParaView is built for X only, so it runs under a private X
# server). On Debian 12, python3-paraview cannot be installed beside libvtk9-dev (it removes it),
# so this check runs on a machine where wetsep was built before python3-paraview was added.
find_program(WETSEP_PVBATCH pvbatch)
find_path(WETSEP_PARAVIEW_PY simple.py PATHS /usr/lib/python3/dist-packages/paraview NO_DEFAULT_PATH)
if(WETSEP_PVBATCH AND WETSEP_XVFB AND WETSEP_PARAVIEW_PY)
  add_test(NAME ParaView.OpensTheSeries
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/regression/paraview_opens.sh
                   $<TARGET_FILE:wetsep_cli> ${WETSEP_PVBATCH} ${CMAKE_SOURCE_DIR})
  set_tests_properties(ParaView.OpensTheSeries PROPERTIES LABELS regression TIMEOUT 300)
endif()
