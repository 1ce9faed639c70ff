set(classes
  vtkHexahedralEXRWriter
  vtkHexahedralLatticeSource
  vtkHexahedralMesh
  vtkHexahedralRayCastMapper
  vtkHexahedralReferenceMapper
  vtkHexahedralVolumeMapper)

set(private_sources
  vtkHexahedralImageComposite.cxx
  vtkHexahedralRayIntegration.cxx)

set(private_headers
  vtkHexahedralImageComposite.h
  vtkHexahedralRayIntegration.h)

# GLSL sources, compiled into the library as strings.
set(shader_files
  shaders/vtkHexahedralBoundaryVS.glsl
  shaders/vtkHexahedralCompositeFS.glsl
  shaders/vtkHexahedralPrecisionDouble.glsl
  shaders/vtkHexahedralPrecisionSingle.glsl
  shaders/vtkHexahedralRayCastFS.glsl
  shaders/vtkHexahedralTruncatedFS.glsl)
foreach (shader_file IN LISTS shader_files)
  vtk_encode_string(
    INPUT         "${shader_file}"
    HEADER_OUTPUT shader_header
    SOURCE_OUTPUT shader_source)
  list(APPEND private_sources "${shader_source}")
  list(APPEND private_headers "${shader_header}")
endforeach ()
# The integration kernels, shared with the kernel tests; named apart from
# their C++ twin vtkHexahedralRayIntegration.h.
vtk_encode_string(
  INPUT         shaders/vtkHexahedralRayIntegration.glsl
  NAME          vtkHexahedralRayIntegrationGLSL
  HEADER_OUTPUT shader_header
  SOURCE_OUTPUT shader_source)
list(APPEND private_sources "${shader_source}")
list(APPEND private_headers "${shader_header}")

vtk_module_add_module(HexRayCast::RenderingHexRayCast
  CLASSES ${classes}
  SOURCES ${private_sources}
  PRIVATE_HEADERS ${private_headers})

vtk_module_include(HexRayCast::RenderingHexRayCast
  PRIVATE "${HEXRAYCAST_GLM_INCLUDE_DIR}")

find_package(OpenEXR CONFIG REQUIRED)
vtk_module_link(HexRayCast::RenderingHexRayCast PRIVATE OpenEXR::OpenEXR)
