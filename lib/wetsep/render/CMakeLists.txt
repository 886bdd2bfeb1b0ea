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
wetsep_layer(wetsep_render PUBLIC wetsep_core PRIVATE wetsep_io ${WETSEP_RENDER_VTK_MODULES}
             X11::X11)
vtk_module_autoinit(TARGETS wetsep_render MODULES ${WETSEP_RENDER_VTK_MODULES})
