# The ParaView plugin: one module, the representation, wrapped for ParaView's
# client-server layer; it links the module built by the project's root
# CMakeLists (HexRayCast::RenderingHexRayCast) rather than rebuilding it.
paraview_add_plugin(HexRayCastPlugin
  REQUIRED_ON_CLIENT
  REQUIRED_ON_SERVER
  VERSION "${PROJECT_VERSION}"
  MODULES HexRayCast::ParaViewHexRayCast
  MODULE_FILES "${CMAKE_CURRENT_SOURCE_DIR}/Representation/vtk.module"
  XML_DOCUMENTATION OFF)
