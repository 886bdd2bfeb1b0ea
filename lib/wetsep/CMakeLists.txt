# The wetsep library. Heavy headers are kept in few translation units (see docs/architecture.md):
#   geometry/  the only place that includes assimp, CGAL and OpenCASCADE (one .cpp each)
#   io/        the only place (with render/) that includes VTK
#   scene/     the only place that includes toml++
# The physics core (core, neighbors, dem, solver) compiles fast and needs none of them.

set(WETSEP_LIB_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/..")

file(GLOB WETSEP_GEOMETRY_SOURCES CONFIGURE_DEPENDS geometry/*.cpp)
add_library(wetsep_geometry STATIC ${WETSEP_GEOMETRY_SOURCES})
target_include_directories(wetsep_geometry PUBLIC ${WETSEP_LIB_ROOT})
target_link_libraries(wetsep_geometry PUBLIC Eigen3::Eigen PRIVATE assimp::assimp CGAL::CGAL)
# STEP / IGES reading and writing, tessellation, the drum's boolean cuts (cad.cpp only).
target_include_directories(wetsep_geometry SYSTEM PRIVATE ${OpenCASCADE_INCLUDE_DIR})
target_link_libraries(wetsep_geometry PRIVATE TKSTEP TKIGES TKXSBase TKSTEPBase TKMesh TKBO TKPrim
                                              TKTopAlgo TKBRep TKG3d TKGeomBase TKMath TKernel)

file(GLOB WETSEP_IO_SOURCES CONFIGURE_DEPENDS io/*.cpp)
add_library(wetsep_io STATIC ${WETSEP_IO_SOURCES})
target_include_directories(wetsep_io PUBLIC ${WETSEP_LIB_ROOT})
target_link_libraries(wetsep_io PUBLIC Eigen3::Eigen PRIVATE ${VTK_LIBRARIES})

file(GLOB WETSEP_SCENE_SOURCES CONFIGURE_DEPENDS scene/*.cpp)
add_library(wetsep_scene STATIC ${WETSEP_SCENE_SOURCES})
target_include_directories(wetsep_scene PUBLIC ${WETSEP_LIB_ROOT})
target_link_libraries(wetsep_scene PUBLIC Eigen3::Eigen PRIVATE tomlplusplus::tomlplusplus)

file(GLOB WETSEP_CORE_SOURCES CONFIGURE_DEPENDS core/*.cpp neighbors/*.cpp dem/*.cpp sph/*.cpp coupling/*.cpp solver/*.cpp
     analysis/*.cpp)
add_library(wetsep STATIC ${WETSEP_CORE_SOURCES})
target_include_directories(wetsep PUBLIC ${WETSEP_LIB_ROOT})
target_compile_definitions(wetsep PUBLIC WETSEP_VERSION="${PROJECT_VERSION}")
target_link_libraries(wetsep PUBLIC wetsep_geometry wetsep_io wetsep_scene Eigen3::Eigen
                                     OpenMP::OpenMP_CXX)

# Pictures (render/): VTK's OpenGL rendering, charts and PNG I/O, drawn off screen on an X display
# (display.cpp starts a private Xvfb when there is none). Linked by the command line only.
set(WETSEP_RENDER_VTK_MODULES
    VTK::RenderingCore VTK::RenderingOpenGL2 VTK::RenderingFreeType VTK::RenderingAnnotation
    VTK::RenderingContext2D VTK::RenderingContextOpenGL2 VTK::ChartsCore VTK::ViewsContext2D
    VTK::IOImage VTK::FiltersCore VTK::FiltersSources VTK::InteractionStyle)
# The VTK targets were imported at the top level: the packages their link interfaces name
# (X11, GLEW, Freetype, MPI, ...) must be visible there too, hence global targets for this call.
# Debian's FiltersExtraction (under ChartsCore and InteractionStyle) links MPI::MPI_C, which
# FindMPI only finds with the C language enabled.
enable_language(C)
set(CMAKE_FIND_PACKAGE_TARGETS_GLOBAL ON)
find_package(VTK REQUIRED COMPONENTS RenderingCore RenderingOpenGL2 RenderingFreeType
             RenderingAnnotation RenderingContext2D RenderingContextOpenGL2 ChartsCore
             ViewsContext2D IOImage FiltersCore FiltersSources InteractionStyle)
find_package(X11 REQUIRED)
unset(CMAKE_FIND_PACKAGE_TARGETS_GLOBAL)
file(GLOB WETSEP_RENDER_SOURCES CONFIGURE_DEPENDS render/*.cpp)
add_library(wetsep_render STATIC ${WETSEP_RENDER_SOURCES})
target_include_directories(wetsep_render PUBLIC ${WETSEP_LIB_ROOT})
target_link_libraries(wetsep_render PUBLIC wetsep_io PRIVATE ${WETSEP_RENDER_VTK_MODULES} X11::X11)
vtk_module_autoinit(TARGETS wetsep_render MODULES ${WETSEP_RENDER_VTK_MODULES})
