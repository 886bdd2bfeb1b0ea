# GoogleTest suites, one executable per test file, labelled by folder (unit, validation,
# regression). Tests read reference data from ../shared/reference (WETSEP_SHARED_DIR) and fall back
# to tests/data/ for files copied there with their headers.
find_package(GTest REQUIRED)
include(GoogleTest)

function(wetsep_add_tests label)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${label}/test_*.cpp)
  foreach(src ${sources})
    get_filename_component(stem ${src} NAME_WE)
    set(target ${label}_${stem})
    add_executable(${target} ${src})
    # Narrowest library: test_io_* need only the VTK layer, test_scene_* the case reader, ...
    if(stem MATCHES "^test_io_")
      set(lib wetsep_io)
    elseif(stem MATCHES "^test_scene_")
      set(lib wetsep_scene)
    elseif(stem MATCHES "^test_cli")
      set(lib wetsep_io)
    elseif(stem MATCHES "^test_geometry_")
      set(lib wetsep_geometry)
    else()
      set(lib wetsep)
    endif()
    target_link_libraries(${target} PRIVATE ${lib} GTest::gtest GTest::gtest_main)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${target} PRIVATE
      WETSEP_SHARED_DIR="${WETSEP_SHARED_DIR}"
      WETSEP_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
      WETSEP_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
      WETSEP_CLI="$<TARGET_FILE:wetsep_cli>")
    if(stem MATCHES "^test_cli")
      add_dependencies(${target} wetsep_cli)
    endif()
    gtest_discover_tests(${target} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endforeach()
endfunction()

wetsep_add_tests(unit)
wetsep_add_tests(validation)
wetsep_add_tests(regression)

# ParaView opens the output as it is: registered where pvbatch, ParaView's Python modules and
# xvfb-run are installed (Debian's ParaView is built for X only, so it runs under a private X
# server). On Debian 12, python3-paraview cannot be installed beside libvtk9-dev (it removes it),
# so this check runs on a machine where wetsep was built before python3-paraview was added.
find_program(WETSEP_PVBATCH pvbatch)
find_program(WETSEP_XVFB_RUN xvfb-run)
find_path(WETSEP_PARAVIEW_PY simple.py PATHS /usr/lib/python3/dist-packages/paraview NO_DEFAULT_PATH)
if(WETSEP_PVBATCH AND WETSEP_XVFB_RUN AND WETSEP_PARAVIEW_PY)
  add_test(NAME ParaView.OpensTheSeries
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/regression/paraview_opens.sh
                   $<TARGET_FILE:wetsep_cli> ${WETSEP_PVBATCH} ${WETSEP_XVFB_RUN} ${CMAKE_SOURCE_DIR})
  set_tests_properties(ParaView.OpensTheSeries PROPERTIES LABELS regression TIMEOUT 300)
endif()
