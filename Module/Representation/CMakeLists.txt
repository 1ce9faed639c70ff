vtk_module_add_module(HexRayCast::ParaViewHexRayCast
  # Built into the plugin library: only the plugin uses it.
  FORCE_STATIC
  CLASSES
    vtkHexahedralVolumePreprocessor
    vtkHexahedralVolumeRepresentation)

paraview_add_server_manager_xmls(
  XMLS HexahedralVolumeRepresentation.xml)
