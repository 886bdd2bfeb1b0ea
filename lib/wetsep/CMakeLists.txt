# The wetsep libraries: one static library (or header-only interface) per folder of
# lib/wetsep/, each linking the layers below it. Layers (each may use only those listed
# after it, never one above; the configure step checks every #include against this):
#
#   validation  drivers of the validation cases (settling, channel, tank, impacts)
#   solver      the run: setup, time loop, output, checkpoints (reads meshes and CAD files)
#   coupling    fluid-solid coupling (drag laws, fluid fraction)
#   sph  dem    the fluid and the solids
#   analysis    separation measures, reference tables (plain functions of positions)
#   neighbors   cell grids
#   geometry    meshes, AABB queries (CGAL headers, no CGAL library), walls, wall sampling
#   geometry/import  mesh and CAD files (assimp, OpenCASCADE), mesh checks (CGAL's exact
#               predicates): linked by the solver and the command line only
#   io          VTK series (VTK, privately)
#   scene       the case file (toml++, privately) and its plain-data Scene
#   models      the registries: contact laws, damping, drag laws, kernels, density diffusion
#               (pure functions and their traits; the schema reads their names)
#   core        types, errors, logging, files, the binary archive, threads
#   render      pictures (VTK rendering, X11): linked by the command line only
#
# The physics layers (core, models, neighbors, geometry, dem, sph, coupling) link none of OpenCASCADE,
# CGAL's libraries (GMP, MPFR), assimp or VTK.

set(WETSEP_LIB_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/..")
set_property(GLOBAL PROPERTY WETSEP_LAYERS "")

# wetsep_layer(TARGET [PUBLIC layer ...] [PRIVATE layer-or-library ...]): the library of the
# current folder's .cpp files (an interface library where there are none). PUBLIC: layers its
# headers include; PRIVATE: what only its .cpp files use.
function(wetsep_layer target)
  cmake_parse_arguments(L "" "" "PUBLIC;PRIVATE" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  if(sources)
    add_library(${target} STATIC ${sources})
    target_include_directories(${target} PUBLIC ${WETSEP_LIB_ROOT})
    target_link_libraries(${target} PUBLIC ${L_PUBLIC} PRIVATE ${L_PRIVATE})
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE ${WETSEP_LIB_ROOT})
    target_link_libraries(${target} INTERFACE ${L_PUBLIC})
  endif()
  set_property(GLOBAL APPEND PROPERTY WETSEP_LAYERS ${target})
  set_property(GLOBAL PROPERTY WETSEP_LAYER_DIR_${target} ${CMAKE_CURRENT_SOURCE_DIR})
  set_property(GLOBAL PROPERTY WETSEP_LAYER_PUBLIC_${target} ${L_PUBLIC})
  set_property(GLOBAL PROPERTY WETSEP_LAYER_PRIVATE_${target} ${L_PRIVATE})
endfunction()

# The layer target of an include's folder ("wetsep/geometry/import/x.hpp" -> wetsep_geometry_import).
function(wetsep_layer_of_include include out)
  string(REGEX REPLACE "^wetsep/(.*)/[^/]*$" "\\1" dir "${include}")
  string(REPLACE "/" "_" dir "${dir}")
  set(${out} wetsep_${dir} PARENT_SCOPE)
endfunction()

# The layers a layer reaches through its PUBLIC layers (itself included).
function(wetsep_public_closure target out)
  set(seen ${target})
  set(todo ${target})
  while(todo)
    list(POP_FRONT todo t)
    get_property(pub GLOBAL PROPERTY WETSEP_LAYER_PUBLIC_${t})
    foreach(d ${pub})
      if(d MATCHES "^wetsep_" AND NOT d IN_LIST seen)
        list(APPEND seen ${d})
        list(APPEND todo ${d})
      endif()
    endforeach()
  endwhile()
  set(${out} ${seen} PARENT_SCOPE)
endfunction()

# Every #include "wetsep/..." of every layer's files against the layers it links: a header may
# include what its PUBLIC layers reach; a .cpp file also what its PRIVATE layers reach. Heavy
# headers only where the table below allows them. A violation stops the configure step, naming
# the file and line.
function(wetsep_check_layers)
  get_property(layers GLOBAL PROPERTY WETSEP_LAYERS)
  set(heavy_vtk "^vtk" "io")
  set(errors "")
  foreach(t ${layers})
    get_property(dir GLOBAL PROPERTY WETSEP_LAYER_DIR_${t})
    get_property(priv GLOBAL PROPERTY WETSEP_LAYER_PRIVATE_${t})
    wetsep_public_closure(${t} public_reach)
    set(private_reach ${public_reach})
    foreach(p ${priv})
      if(p MATCHES "^wetsep_")
        wetsep_public_closure(${p} r)
        list(APPEND private_reach ${r})
      endif()
    endforeach()
    file(GLOB files ${dir}/*.hpp ${dir}/*.cpp)
    foreach(f ${files})
      file(STRINGS ${f} lines REGEX "^#include [<\"]")
      file(RELATIVE_PATH rel ${CMAKE_SOURCE_DIR} ${f})
      foreach(line ${lines})
        if(line MATCHES "^#include \"(wetsep/[^\"]+)\"")
          wetsep_layer_of_include(${CMAKE_MATCH_1} layer)
          if(f MATCHES "\\.hpp$")
            set(reach ${public_reach})
          else()
            set(reach ${private_reach})
          endif()
          if(NOT layer IN_LIST reach)
            string(APPEND errors "\n  ${rel}: ${line}: ${t} does not link ${layer}")
          endif()
        elseif(line MATCHES "^#include <(vtk|mpi\\.h|CGAL/|assimp/|toml\\+\\+/|[A-Z][A-Za-z0-9]*_[A-Za-z0-9_]*\\.hxx|Standard|TopoDS|BRep|STEP|IGES)")
          set(lib "${CMAKE_MATCH_1}")
          set(allowed "")
          if(lib MATCHES "^vtk")
            set(allowed wetsep_io wetsep_render)
          elseif(lib STREQUAL "CGAL/")
            set(allowed wetsep_geometry wetsep_geometry_import)
          elseif(lib STREQUAL "toml++/")
            set(allowed wetsep_scene)
          elseif(lib STREQUAL "mpi.h")
            set(allowed wetsep_parallel)
          else()  # assimp, OpenCASCADE
            set(allowed wetsep_geometry_import)
          endif()
          if(NOT t IN_LIST allowed)
            string(APPEND errors "\n  ${rel}: ${line}: only ${allowed} may include it")
          endif()
        endif()
      endforeach()
    endforeach()
  endforeach()
  if(errors)
    message(FATAL_ERROR "wetsep: includes that cross the layers:${errors}")
  endif()
endfunction()

add_subdirectory(core)
add_subdirectory(models)
add_subdirectory(scene)
add_subdirectory(io)
add_subdirectory(geometry)
add_subdirectory(geometry/import)
add_subdirectory(neighbors)
add_subdirectory(decomposition)
add_subdirectory(parallel)
add_subdirectory(analysis)
add_subdirectory(dem)
add_subdirectory(sph)
add_subdirectory(coupling)
add_subdirectory(solver)
add_subdirectory(validation)
add_subdirectory(render)
wetsep_check_layers()

# Everything but the pictures, for the command line.
add_library(wetsep INTERFACE)
target_link_libraries(wetsep INTERFACE wetsep_validation wetsep_solver wetsep_geometry_import
                                       wetsep_io wetsep_scene wetsep_parallel)
