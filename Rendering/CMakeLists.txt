set(classes
  vtkHexahedralLatticeSource
  vtkHexahedralMesh
  vtkHexahedralMeshBuffers
  vtkHexahedralRayCastMapper
  vtkHexahedralReferenceMapper
  vtkHexahedralVolumeMapper)
if (HEXRAYCAST_ENABLE_OPENEXR)
  list(APPEND classes vtkHexahedralEXRWriter)
endif ()

set(private_sources
  vtkHexahedralImageComposite.cxx
  vtkHexahedralRayIntegration.cxx
  vtkHexahedralWalk.cxx)

set(private_headers
  vtkHexahedralImageComposite.h
  vtkHexahedralRayIntegration.h
  vtkHexahedralTextureBuffer.h
  vtkHexahedralThreads.h
  vtkHexahedralWalk.h)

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
# A cell's frame from its points, shared with the walk test; its C++ twin is
# vtkHexahedralMesh::ComputeCellFrame.
vtk_encode_string(
  INPUT         shaders/vtkHexahedralCellFrame.glsl
  NAME          vtkHexahedralCellFrameGLSL
  HEADER_OUTPUT shader_header
  SOURCE_OUTPUT shader_source)
list(APPEND private_sources "${shader_source}")
list(APPEND private_headers "${shader_header}")
# The mesh's buffers and their accessors; their C++ owner is vtkHexahedralMeshBuffers.
vtk_encode_string(
  INPUT         shaders/vtkHexahedralMeshBuffers.glsl
  NAME          vtkHexahedralMeshBuffersGLSL
  HEADER_OUTPUT shader_header
  SOURCE_OUTPUT shader_source)
list(APPEND private_sources "${shader_source}")
list(APPEND private_headers "${shader_header}")
# The isoparametric field model; its C++ twin is vtkHexahedralIsoparametric.h.
vtk_encode_string(
  INPUT         shaders/vtkHexahedralIsoparametric.glsl
  NAME          vtkHexahedralIsoparametricGLSL
  HEADER_OUTPUT shader_header
  SOURCE_OUTPUT shader_source)
list(APPEND private_sources "${shader_source}")
list(APPEND private_headers "${shader_header}")
# The walk's exit test, shared with the walk test; its C++ twin is vtkHexahedralWalk.h.
vtk_encode_string(
  INPUT         shaders/vtkHexahedralWalk.glsl
  NAME          vtkHexahedralWalkGLSL
  HEADER_OUTPUT shader_header
  SOURCE_OUTPUT shader_source)
list(APPEND private_sources "${shader_source}")
list(APPEND private_headers "${shader_header}")

vtk_module_add_module(HexRayCast::RenderingHexRayCast
  CLASSES ${classes}
  SOURCES ${private_sources}
  PRIVATE_HEADERS ${private_headers})

# No fused multiply-adds: the walk's side products must round alike in
# every cell and as the GLSL twin's (precise) do.
vtk_module_compile_options(HexRayCast::RenderingHexRayCast
  PRIVATE $<$<OR:$<CXX_COMPILER_ID:GNU>,$<CXX_COMPILER_ID:Clang>>:-ffp-contract=off>)

# Inline functions (glm's, the walk's templates) are not exported, so the
# library calls them directly instead of through its procedure linkage
# table, and may inline them (as VTK builds its own modules).
set_target_properties(RenderingHexRayCast PROPERTIES VISIBILITY_INLINES_HIDDEN ON)

vtk_module_include(HexRayCast::RenderingHexRayCast
  PRIVATE "${HEXRAYCAST_GLM_INCLUDE_DIR}")

if (HEXRAYCAST_ENABLE_OPENEXR)
  vtk_module_link(HexRayCast::RenderingHexRayCast PRIVATE OpenEXR::OpenEXR)
endif ()
