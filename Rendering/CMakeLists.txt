set(classes
  vtkHexahedralLatticeSource
  vtkHexahedralMesh
  vtkHexahedralReferenceMapper)

set(private_sources
  vtkHexahedralMapperSupport.cxx
  vtkHexahedralRayIntegration.cxx)

set(private_headers
  vtkHexahedralMapperSupport.h
  vtkHexahedralRayIntegration.h)

vtk_module_add_module(HexRayCast::RenderingHexRayCast
  CLASSES ${classes}
  SOURCES ${private_sources}
  PRIVATE_HEADERS ${private_headers})

vtk_module_include(HexRayCast::RenderingHexRayCast
  PRIVATE "${HEXRAYCAST_GLM_INCLUDE_DIR}")
