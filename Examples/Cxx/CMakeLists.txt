# A C++ user's project: find the installed module and render the default scene.
cmake_minimum_required(VERSION 3.12)
project(HexRayCastExample CXX)

find_package(HexRayCast REQUIRED)
find_package(VTK REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonSystem IOImage RenderingCore RenderingOpenGL2)

add_executable(RenderDefaultScene RenderDefaultScene.cxx)
target_link_libraries(RenderDefaultScene
  PRIVATE HexRayCast::RenderingHexRayCast VTK::CommonSystem VTK::IOImage VTK::RenderingCore
          VTK::RenderingOpenGL2)
vtk_module_autoinit(TARGETS RenderDefaultScene
  MODULES HexRayCast::RenderingHexRayCast VTK::RenderingOpenGL2)
