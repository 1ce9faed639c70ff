// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkHexahedralReferenceMapper
 * @brief   The C++ ray caster of hexahedral meshes: the CPU path and the reference.
 *
 * vtkHexahedralReferenceMapper computes the volume-rendering integral through
 * the hexahedra of a vtkUnstructuredGrid exactly as the GPU mapper does, in
 * double precision on the CPU. It is the ground truth that the GPU mapper,
 * the quadrature orders and VTK's own volume mappers are measured against.
 * Its mesh is packed in double precision (UseDoublePrecision, on by default
 * here); with UseDoublePrecision off, as vtkHexahedralRayCastMapper's CPU
 * path has it by default, it reads the mesh rounded to single precision
 * (GetBytesPerCell) and still computes in double.
 *
 * A ray enters the mesh through a boundary triangle (found with a bounding
 * volume hierarchy; a ray that starts inside the mesh starts in the cell that
 * holds its origin), walks from cell to cell through the face neighbours of
 * vtkHexahedralMesh, leaving each cell through the triangle its line crosses
 * outwards (vtkHexahedralWalk.h: signed-volume tests of the line against the
 * edges, decided alike in both cells of a face and by the GPU mapper's
 * twin), and re-enters at the next boundary
 * triangle where the mesh has holes or is not convex. In each cell the field
 * along the ray is a cubic in t; it is split at its extrema and at the
 * crossings of transfer-function nodes (bracketed Newton), and each piece is
 * integrated with the exact optical depth and either
 *
 * - GAUSS: the Gauss-Legendre rule with NumberOfGaussPoints points, with
 *   early termination at EarlyTerminationOpacity (what the GPU does), or
 * - ADAPTIVE: adaptive quadrature to an absolute Tolerance per ray (the
 *   ground truth; no early termination).
 *
 * **Optical model.** It is VTK's unstructured-grid model
 * (vtkUnstructuredGridPartialPreIntegration): the extinction coefficient is
 * the scalar opacity divided by the scalar opacity unit distance, the colour
 * is the colour transfer function; both are linear in the scalar between the
 * nodes of the two transfer functions (the union of their nodes) and constant
 * beyond the first and last node. Emission is colour times extinction. The
 * result is premultiplied RGB over a black background and alpha = 1 -
 * transmittance. Only the first component's transfer functions are used;
 * colour nodes' midpoint and sharpness and non-RGB colour spaces are not
 * modelled (the colour is linear in RGB between nodes). Distances are world
 * distances: the ray is mapped into the data through the inverse of the
 * volume's matrix with its parameter unchanged.
 *
 * The scalars are chosen as by every VTK mapper (SetScalarMode,
 * SelectScalarArray): point data (a trilinear field in each cell) or cell
 * data (a constant in each cell). A multi-component array is reduced by
 * VectorMode (magnitude by default, or one component).
 *
 * **Intensity projections.** MAXIMUM_INTENSITY_BLEND and
 * MINIMUM_INTENSITY_BLEND: the largest or smallest value of the field along
 * the ray (vtkHexahedralRayIntegration::CubicExtreme in each cell), mapped
 * as vtkGPUVolumeRayCastMapper maps it (ProjectedColor); RenderImage adds
 * "ProjectedScalar" and "ProjectedDepth", IntegrateRay sets
 * GetLastRayProjectedValue and GetLastRayProjectedDistance.
 *
 * **Iso-surfaces.** With the blend mode ISOSURFACE_BLEND (VTK's value) the
 * rays show only the iso-surfaces of the volume property's iso-surface values
 * (vtkVolumeProperty::GetIsoSurfaceValues); with COMPOSITE_ISOSURFACE_BLEND
 * the surfaces are composited inside the volume's emission at their exact
 * depth; COMPOSITE_BLEND (the default) ignores them. Every crossing of every
 * value in every cell counts, in order: the monotone pieces of the cubic are
 * searched with the same bracketed Newton as the transfer-function nodes,
 * and a root at a face, a vertex or a tangent (double) root is counted once
 * (see vtkHexahedralRayIntegration::IsoSurfaceTrack). A surface takes the
 * colour of the colour transfer function at its value and, as its opacity
 * per crossing, the scalar opacity function's value there. With the
 * property's Shade on it is lit with Blinn-Phong (the property's ambient,
 * diffuse, specular and specular power, the renderer's lights, two-sided),
 * using the normal of the trilinear field's gradient carried from the
 * cell's frame to world space; with Shade off it takes its colour unlit.
 *
 * **Rendering.** Render() is the CPU path of vtkHexahedralRayCastMapper (which
 * uses it when its render mode says so) and works as a mapper of its own:
 * the rays are cast in parallel with vtkSMPTools over 16 x 16 tiles of the image, one
 * every ImageSampleDistance pixels (level of detail, see
 * vtkHexahedralVolumeMapper); they stop at the depth of the opaque geometry
 * already drawn, and the image (in float, one texel a ray) is blended over
 * the scene, premultiplied, as the GPU path blends its own
 * (vtkHexahedralImageComposite). CaptureFloatImage
 * keeps the rays' own values. A cell whose field range
 * (vtkHexahedralMesh::GetCellScalarRanges) the transfer function maps to zero
 * extinction, and that holds no iso-surface value shown, is crossed without
 * integrating (exactly: it adds nothing); this classification is redone when
 * the transfer function, the iso values, the blend mode or the mesh change,
 * never when the camera moves. RenderImage() and IntegrateRay() give
 * double-precision results for tests and reports.
 *
 * @sa vtkHexahedralMesh
 */

#ifndef vtkHexahedralReferenceMapper_h
#define vtkHexahedralReferenceMapper_h

#include "vtkRenderingHexRayCastModule.h" // For export macro
#include "vtkHexahedralVolumeMapper.h"

#include <memory> // For std::unique_ptr
#include <vector> // For the scene's depth

class vtkCamera;
class vtkDataArray;
class vtkHexahedralMesh;
class vtkIdList;
class vtkImageData;
class vtkRenderer;
class vtkVolume;

class VTKRENDERINGHEXRAYCAST_EXPORT vtkHexahedralReferenceMapper : public vtkHexahedralVolumeMapper
{
public:
  static vtkHexahedralReferenceMapper* New();
  vtkTypeMacro(vtkHexahedralReferenceMapper, vtkHexahedralVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum IntegrationModes
  {
    GAUSS = 0,
    ADAPTIVE = 1
  };

  ///@{
  /// GAUSS (the GPU's method, default) or ADAPTIVE (the ground truth).
  vtkSetClampMacro(IntegrationMode, int, GAUSS, ADAPTIVE);
  vtkGetMacro(IntegrationMode, int);
  void SetIntegrationModeToGauss() { this->SetIntegrationMode(GAUSS); }
  void SetIntegrationModeToAdaptive() { this->SetIntegrationMode(ADAPTIVE); }
  ///@}

  ///@{
  /// Absolute tolerance of each ray's colour in ADAPTIVE mode (default 1e-10).
  vtkSetClampMacro(Tolerance, double, 1e-15, 1e-2);
  vtkGetMacro(Tolerance, double);
  ///@}

  /**
   * Pack the input now (if it changed) and return the mesh; rendering calls
   * this itself. Also builds the hierarchy of boundary triangles that rays
   * enter by.
   */
  vtkHexahedralMesh* UpdateMesh() override;

  /**
   * How often the cells were classified as invisible or not (once per change
   * of the transfer function, the iso values, the blend mode or the mesh).
   */
  vtkGetMacro(NumberOfCellClassifications, int);

  /**
   * Render the image seen by `camera` at width x height pixels into `output`:
   * a double point array "RGBA" (premultiplied colour, alpha), one ray through
   * each pixel centre, and an int array "Cells" (cells each ray visited);
   * a ray whose pixel no screen rectangle of the boundary's boxes touches
   * is not cast, and gives what a ray that meets nothing gives.
   * The camera's clipping range bounds the rays. Pixels are computed in
   * parallel with vtkSMPTools, on its STDThread backend where the default
   * is Sequential (as in Debian's VTK) and VTK_SMP_BACKEND_IN_USE names none.
   * Iso-surfaces are lit by a white headlight. When the blend mode shows
   * iso-surfaces the output also has, per pixel, the first surface
   * crossing: "SurfaceDepth" (its t, world distance from the near plane; -1
   * where none), "SurfaceNormal" (the unit gradient of the field there, world
   * coordinates), "SurfaceSlope" (|df/dt| there) and "SurfaceGradient"
   * (|grad f| there, world coordinates).
   */
  void RenderImage(vtkVolume* volume, vtkCamera* camera, int width, int height, vtkImageData* output);

  /// The same, seen by the renderer's camera at its size, lit by its lights.
  void RenderImage(vtkRenderer* renderer, vtkVolume* volume, vtkImageData* output);

  /**
   * Integrate one ray origin + t direction (world coordinates, t in world
   * units along the direction as given, normalised internally) for t in
   * [tMin, tMax]. rgba receives premultiplied colour and alpha.
   */
  void IntegrateRay(vtkVolume* volume, const double origin[3], const double direction[3],
    double tMin, double tMax, double rgba[4]);

  /**
   * The same, with iso-surfaces lit by the renderer's lights (the other
   * form lights them by a white headlight along the ray).
   */
  void IntegrateRay(vtkRenderer* renderer, vtkVolume* volume, const double origin[3],
    const double direction[3], double tMin, double tMax, double rgba[4]);

  /**
   * A priori bound on |GAUSS - exact| of the colour of this ray (maximum over
   * channels), from the Bernstein-ellipse bound of Gauss-Legendre quadrature
   * applied to every span, weighted by its transmittance; early termination
   * is not applied. See Documentation/Method.md for the derivation.
   */
  double ComputeGaussErrorBound(vtkVolume* volume, const double origin[3],
    const double direction[3], double tMin, double tMax);

  ///@{
  /// Statistics of the last IntegrateRay: cells visited, spans integrated, boundary entries.
  vtkGetMacro(LastRayNumberOfCells, int);
  vtkGetMacro(LastRayNumberOfSpans, int);
  vtkGetMacro(LastRayNumberOfEntries, int);
  ///@}

  /**
   * The packed cells the last IntegrateRay visited, in order (a cell left
   * at once, through an edge or a vertex, counts too); for tests that follow
   * the walk.
   */
  void GetLastRayCells(vtkIdList* cells);

  ///@{
  /**
   * The last IntegrateRay's first iso-surface crossing: its t (-1 if none)
   * and the unit field gradient there (world coordinates).
   */
  vtkGetMacro(LastRaySurfaceDistance, double);
  vtkGetVector3Macro(LastRaySurfaceNormal, double);
  ///@}

  ///@{
  /**
   * With maximum or minimum intensity projection, the last IntegrateRay's
   * projected value and its t (-1 if the ray met no cell).
   */
  vtkGetMacro(LastRayProjectedValue, double);
  vtkGetMacro(LastRayProjectedDistance, double);
  ///@}

  /// Rays of the last RenderImage or Render that hit MaximumStepsPerRay.
  vtkGetMacro(NumberOfTruncatedRays, vtkIdType);

  ///@{
  /// Cell steps and cells crossed without integrating in the last RenderImage or Render.
  vtkGetMacro(NumberOfCellSteps, vtkIdType);
  vtkGetMacro(NumberOfSkippedCells, vtkIdType);
  ///@}

  /// Segments of the last RenderImage or Render whose field stays strictly
  /// inside one piece of the transfer function, integrated without its
  /// node search (volume without iso-surfaces; the same spans and optics,
  /// to the bit, as the search gives).
  vtkGetMacro(NumberOfSegmentsWithinPiece, vtkIdType);

  void Render(vtkRenderer* renderer, vtkVolume* volume) override;
  void ReleaseGraphicsResources(vtkWindow* window) override;

protected:
  vtkHexahedralReferenceMapper();
  ~vtkHexahedralReferenceMapper() override;

  int IntegrationMode = GAUSS;
  double Tolerance = 1e-10;
  int LastRayNumberOfCells = 0;
  int LastRayNumberOfSpans = 0;
  int LastRayNumberOfEntries = 0;
  double LastRaySurfaceDistance = -1.0;
  double LastRaySurfaceNormal[3] = { 0.0, 0.0, 0.0 };
  double LastRayProjectedValue = 0.0;
  double LastRayProjectedDistance = -1.0;
  vtkIdType NumberOfTruncatedRays = 0;
  vtkIdType NumberOfCellSteps = 0;
  vtkIdType NumberOfSkippedCells = 0;
  vtkIdType NumberOfSegmentsWithinPiece = 0;
  int NumberOfCellClassifications = 0;

private:
  vtkHexahedralReferenceMapper(const vtkHexahedralReferenceMapper&) = delete;
  void operator=(const vtkHexahedralReferenceMapper&) = delete;

  bool PrepareScene(vtkVolume* volume);
  void TraceRay(vtkVolume* volume, const double origin[3], const double direction[3], double tMin,
    double tMax, double rgba[4]);
  void RenderRays(vtkVolume* volume, vtkCamera* camera, int width, int height, double aspect,
    const float* depth, vtkImageData* output);
  std::vector<float> ReadSceneDepth(vtkRenderer* renderer, int width, int height);
  void CaptureFloatRays();
  void DisplayImage(vtkRenderer* renderer, vtkVolume* volume);

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
};

#endif
