// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkHexahedralVolumeRepresentation
 * @brief   ParaView's unstructured-grid volume representation with
 *          vtkHexahedralRayCastMapper.
 *
 * vtkHexahedralVolumeRepresentation is the "Hexahedral Volume"
 * representation of the HexRayCast plugin. It is
 * vtkUnstructuredGridVolumeRepresentation (colour array selection, colour
 * map, scalar opacity function and unit distance, the LOD surface while
 * interacting, ordered compositing in parallel) with two changes:
 *
 * - its active mapper is a vtkHexahedralRayCastMapper, registered with
 *   AddVolumeMapper under the name "Hexahedral ray cast";
 * - the data go through vtkHexahedralVolumePreprocessor, which keeps the
 *   cells as they are: the superclass's preprocessor splits every cell into
 *   tetrahedra, which this mapper does not draw.
 *
 * The mapper's own options are forwarded (RequestedRenderMode,
 * AutoAdjustSampleDistances, NumberOfGaussPoints,
 * UseDoublePrecision, MaximumNumberOfPasses, EarlyTerminationOpacity,
 * MaximumStepsPerRay, and the blend mode that shows the volume, its
 * iso-surfaces or both). The iso-surface values and the surfaces' shading
 * (Shade, Ambient, Diffuse, Specular, SpecularPower) go to the volume
 * property, where the mapper reads them, as VTK's volume mappers do. A
 * multi-component array is reduced as the colour map says (magnitude or one
 * component).
 *
 * Colouring by a point array gives each cell the trilinear field through its
 * vertices; by a cell array, the cell's own value, constant inside it (the
 * superclass passes the array's association to the mapper's scalar mode).
 *
 * In parallel (pvbatch or pvserver under MPI) the superclass asks the view
 * to redistribute the cells so that every cell is on exactly one rank
 * (vtkRedistributeDataSetFilter, boundary cells assigned uniquely) and to
 * composite the ranks' images in visibility order (IceT); each rank's
 * mapper packs and renders only its own cells.
 *
 * @sa vtkHexahedralRayCastMapper vtkUnstructuredGridVolumeRepresentation
 */

#ifndef vtkHexahedralVolumeRepresentation_h
#define vtkHexahedralVolumeRepresentation_h

#include "vtkHexahedralVolumePreprocessor.h" // For the member
#include "vtkNew.h"                            // For vtkNew
#include "vtkParaViewHexRayCastModule.h"       // For export macro
#include "vtkUnstructuredGridVolumeRepresentation.h"

class vtkHexahedralRayCastMapper;

class VTKPARAVIEWHEXRAYCAST_EXPORT vtkHexahedralVolumeRepresentation
  : public vtkUnstructuredGridVolumeRepresentation
{
public:
  static vtkHexahedralVolumeRepresentation* New();
  vtkTypeMacro(vtkHexahedralVolumeRepresentation, vtkUnstructuredGridVolumeRepresentation);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// The name under which the mapper is registered (AddVolumeMapper).
  static const char* GetMapperName() { return "Hexahedral ray cast"; }

  ///@{
  /// Forwarded to vtkHexahedralRayCastMapper.
  void SetNumberOfGaussPoints(int value);
  int GetNumberOfGaussPoints();
  void SetUseDoublePrecision(bool value);
  bool GetUseDoublePrecision();
  void SetMaximumNumberOfPasses(int value);
  int GetMaximumNumberOfPasses();
  void SetEarlyTerminationOpacity(double value);
  double GetEarlyTerminationOpacity();
  void SetMaximumStepsPerRay(int value);
  int GetMaximumStepsPerRay();
  void SetRequestedRenderMode(int value);
  int GetRequestedRenderMode();
  void SetAutoAdjustSampleDistances(int value);
  int GetAutoAdjustSampleDistances();
  ///@}

  ///@{
  /**
   * What the rays show: the volume (vtkHexahedralRayCastMapper::COMPOSITE_BLEND,
   * 0), the maximum or minimum intensity projection (1, 2), its iso-surfaces
   * alone (ISOSURFACE_BLEND, 5) or the surfaces inside the volume
   * (COMPOSITE_ISOSURFACE_BLEND, 32).
   */
  void SetBlendMode(int mode);
  int GetBlendMode();
  ///@}

  ///@{
  /// The normals that light the iso-surfaces: smooth (1, the default) or exact (0).
  void SetSurfaceNormalMode(int mode);
  int GetSurfaceNormalMode();
  ///@}

  ///@{
  /// The field inside the cells: fitted (0, the default) or VTK's
  /// isoparametric interpolation (1, drawn by the CPU path).
  void SetFieldModel(int model);
  int GetFieldModel();
  ///@}

  ///@{
  /// The iso-surface values, set as ParaView sets a contour filter's values.
  void SetIsoSurfaceValue(int i, double value);
  void SetNumberOfIsoSurfaces(int count);
  ///@}

  ///@{
  /// The iso-surfaces' lighting: the volume property's shading and material.
  void SetShade(bool shade);
  void SetAmbient(double value);
  void SetDiffuse(double value);
  void SetSpecular(double value);
  void SetSpecularPower(double value);
  ///@}

  /**
   * Block selection of a composite input, forwarded to this class's
   * preprocessor. They hide the superclass's methods of the same names
   * (which are not virtual), so that ParaView's Assembly and BlockSelectors
   * properties reach the preprocessor that is used.
   */
  void SetActiveAssembly(const char* name);
  void AddBlockSelector(const char* selector);
  void RemoveAllBlockSelectors();

  /**
   * The mapper, for scripts that read what it did (passes, uploads, the
   * float image). In pvpython, import hexraycast first so that it comes back
   * with its own type.
   */
  vtkAbstractVolumeMapper* GetHexahedralMapper();

protected:
  vtkHexahedralVolumeRepresentation();
  ~vtkHexahedralVolumeRepresentation() override;

  /**
   * The superclass's parameters, then the colour map's vector mode, and the
   * cell-data check.
   */
  void UpdateMapperParameters() override;

  /**
   * The superclass's, with vtkHexahedralVolumePreprocessor in place of the
   * tetrahedralising preprocessor.
   */
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  vtkNew<vtkHexahedralVolumePreprocessor> HexahedralPreprocessor;

  vtkHexahedralRayCastMapper* HexahedralMapper;

private:
  vtkHexahedralVolumeRepresentation(const vtkHexahedralVolumeRepresentation&) = delete;
  void operator=(const vtkHexahedralVolumeRepresentation&) = delete;
};

#endif
