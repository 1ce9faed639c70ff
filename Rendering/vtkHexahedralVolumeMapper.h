// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkHexahedralVolumeMapper
 * @brief   What the module's two ray casters share: their options, their
 *          packed mesh and their level of detail.
 *
 * vtkHexahedralVolumeMapper is the abstract base of the module's mappers, as
 * vtkGPUVolumeRayCastMapper is of VTK's OpenGL ray caster:
 *
 * - vtkHexahedralReferenceMapper, the C++ ray caster (the CPU path and the
 *   adaptive ground truth), and
 * - vtkHexahedralRayCastMapper, the mapper users create: it renders with its
 *   OpenGL ray caster (the GPU path) or with the C++ one, as its requested
 *   render mode says, and by default picks the C++ one where OpenGL is a
 *   software rasterizer.
 *
 * Both integrate the same optical model with the same options (blend mode,
 * Gauss-Legendre points, early termination, the step bound, the selected
 * scalars and how a vector becomes a scalar) over one packed mesh
 * (vtkHexahedralMesh), which is repacked only when the input, the selected
 * array or the mesh's own settings change.
 *
 * **Level of detail** follows vtkUnstructuredGridVolumeRayCastMapper: a frame
 * casts one ray every ImageSampleDistance pixels and the image is stretched
 * over the viewport. With AutoAdjustSampleDistances on, the distance of a
 * frame is scaled by the square root of the last frame's time over 80 % of
 * the volume's allocated render time (which the render window's desired
 * update rate sets; the rest is left to the window's other work) and held
 * within [MinimumImageSampleDistance,
 * MaximumImageSampleDistance]. A still render (a window whose desired update
 * rate is below InteractiveUpdateRate, as vtkSmartVolumeMapper decides) always
 * uses MinimumImageSampleDistance, one ray per pixel by default.
 *
 * @sa vtkHexahedralRayCastMapper vtkHexahedralReferenceMapper vtkHexahedralMesh
 */

#ifndef vtkHexahedralVolumeMapper_h
#define vtkHexahedralVolumeMapper_h

#include "vtkRenderingHexRayCastModule.h" // For export macro
#include "vtkSmartPointer.h"              // For the shared mesh
#include "vtkUnstructuredGridVolumeMapper.h"

class vtkHexahedralMesh;
class vtkImageData;
class vtkRenderer;
class vtkTimerLog;
class vtkUnstructuredGrid;
class vtkVolume;

class VTKRENDERINGHEXRAYCAST_EXPORT vtkHexahedralVolumeMapper
  : public vtkUnstructuredGridVolumeMapper
{
public:
  vtkTypeMacro(vtkHexahedralVolumeMapper, vtkUnstructuredGridVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum VectorModes
  {
    MAGNITUDE = 0,
    COMPONENT = 1
  };

  /**
   * What the rays show, set with SetBlendMode: the volume (COMPOSITE_BLEND,
   * the default), the largest or smallest value of the field along each ray
   * (MAXIMUM_INTENSITY_BLEND, MINIMUM_INTENSITY_BLEND: exact, from each
   * cell's cubic, mapped through the colour and scalar opacity functions as
   * vtkGPUVolumeRayCastMapper maps them), its iso-surfaces alone
   * (ISOSURFACE_BLEND), or the surfaces inside the volume
   * (COMPOSITE_ISOSURFACE_BLEND); vtkVolumeMapper's values. Other modes
   * render as COMPOSITE_BLEND, with an error.
   */
  enum BlendModes
  {
    COMPOSITE_BLEND = 0,
    MAXIMUM_INTENSITY_BLEND = 1,
    MINIMUM_INTENSITY_BLEND = 2,
    ISOSURFACE_BLEND = 5,
    COMPOSITE_ISOSURFACE_BLEND = 32
  };
  void SetBlendModeToMinimumIntensity() { this->SetBlendMode(MINIMUM_INTENSITY_BLEND); }
  void SetBlendModeToIsoSurface() { this->SetBlendMode(ISOSURFACE_BLEND); }
  void SetBlendModeToCompositeIsoSurface() { this->SetBlendMode(COMPOSITE_ISOSURFACE_BLEND); }

  /**
   * The normals that light iso-surfaces (with the volume property's Shade
   * on). SMOOTH_NORMALS (the default): the point gradients
   * (vtkHexahedralMesh::GetPointGradient, the mean of the cells' gradients
   * at each point) interpolated trilinearly in the cell's frame at the exact
   * hit: continuous across cells, as the interpolated normals of marching
   * cubes look (Documentation/IsoSurfaces/hydrogen.md shows both).
   * EXACT_NORMALS: the fitted field's own gradient at the hit, which turns
   * from one cell to the next where their fields meet at an angle, so that
   * lit surfaces show the cells. Positions are exact either way. The gradients cost
   * 12 B per point, computed (and on the GPU path uploaded) only while
   * smooth normals light surfaces, and kept until the next packing. Cell
   * data's surfaces always take their face's normal.
   */
  enum SurfaceNormalModes
  {
    EXACT_NORMALS = 0,
    SMOOTH_NORMALS = 1
  };
  vtkSetClampMacro(SurfaceNormalMode, int, EXACT_NORMALS, SMOOTH_NORMALS);
  vtkGetMacro(SurfaceNormalMode, int);
  void SetSurfaceNormalModeToExact() { this->SetSurfaceNormalMode(EXACT_NORMALS); }
  void SetSurfaceNormalModeToSmooth() { this->SetSurfaceNormalMode(SMOOTH_NORMALS); }

  /**
   * The field inside a cell. FITTED_FIELD (default): the polynomial fitted
   * through its vertex values in its frame (vtkHexahedralMesh), a cubic along
   * every ray, which is VTK's own interpolation in parallelepipeds, affine
   * wedges and tetrahedra. ISOPARAMETRIC_FIELD: VTK's interpolation in every
   * cell (trilinear in the cell's parametric coordinates, found by Newton's
   * method, as vtkHexahedron::EvaluatePosition and vtkProbeFilter find
   * them), approximated along the ray in each cell where it differs by
   * cubics within FieldTolerance; the cubics go through the same splitting,
   * quadrature, iso-surfaces and projections, on both paths. Not with cell
   * data, whose field is constant in each cell. See Documentation/FieldModels.md.
   */
  enum FieldModels
  {
    FITTED_FIELD = 0,
    ISOPARAMETRIC_FIELD = 1
  };
  vtkSetClampMacro(FieldModel, int, FITTED_FIELD, ISOPARAMETRIC_FIELD);
  vtkGetMacro(FieldModel, int);
  void SetFieldModelToFitted() { this->SetFieldModel(FITTED_FIELD); }
  void SetFieldModelToIsoparametric() { this->SetFieldModel(ISOPARAMETRIC_FIELD); }

  /**
   * The largest difference allowed between the isoparametric field and the
   * cubics that approximate it along a ray, as a fraction of the mesh's
   * scalar range (default 1e-6, 1e-14 to 1e-2). The adaptive ground truth
   * (vtkHexahedralReferenceMapper's ADAPTIVE mode) takes 1e-12 instead
   * where that is smaller.
   */
  vtkSetClampMacro(FieldTolerance, double, 1e-14, 1e-2);
  vtkGetMacro(FieldTolerance, double);

  ///@{
  /**
   * Gauss-Legendre points per span (1 to 16, default 3). The OpenGL path
   * has rules up to 8 points and uses 8 for more.
   */
  vtkSetClampMacro(NumberOfGaussPoints, int, 1, 16);
  vtkGetMacro(NumberOfGaussPoints, int);
  ///@}

  ///@{
  /**
   * A ray stops once its opacity reaches this (default 0.99999; 1 never
   * stops). The colour a stopped ray misses is at most 1 - this value: at
   * VTK's customary 0.99 that is up to 1e-2 on opaque pixels (an RGB RMSE
   * of 2.4e-3 on SampleStructGrid), at 0.9999 1e-4 (2e-6 there, for 20 %
   * more cell steps, but 1.3e-5 on the opaque box lattices), at 0.99999
   * 1e-5 (the lattices within 3.7e-6, for 3 % more steps than at 0.9999).
   */
  vtkSetClampMacro(EarlyTerminationOpacity, double, 0.0, 1.0);
  vtkGetMacro(EarlyTerminationOpacity, double);
  ///@}

  ///@{
  /**
   * Bound on the cell steps of one ray (on the OpenGL path: of one ray in
   * one depth-peeling pass; on the C++ path: of the whole ray, re-entries
   * included). Rays that reach it stop there and are counted in a warning.
   * Default 10000; vtkHexahedralReferenceMapper's own default is 100000.
   */
  vtkSetClampMacro(MaximumStepsPerRay, int, 1, VTK_INT_MAX);
  vtkGetMacro(MaximumStepsPerRay, int);
  ///@}

  ///@{
  /// How a multi-component array becomes a scalar: MAGNITUDE (default) or COMPONENT.
  vtkSetClampMacro(VectorMode, int, MAGNITUDE, COMPONENT);
  vtkGetMacro(VectorMode, int);
  vtkSetClampMacro(VectorComponent, int, 0, 3);
  vtkGetMacro(VectorComponent, int);
  ///@}

  ///@{
  /**
   * Use double precision (default off). The packed mesh is kept in this
   * precision (vtkHexahedralMesh::UseDoublePrecision): in single precision
   * the OpenGL path stores and computes in float, and the C++ path reads the
   * float mesh and computes in double. In double precision the OpenGL path
   * needs GL_ARB_gpu_shader_fp64. vtkHexahedralReferenceMapper turns it on.
   */
  vtkSetMacro(UseDoublePrecision, bool);
  vtkGetMacro(UseDoublePrecision, bool);
  vtkBooleanMacro(UseDoublePrecision, bool);
  ///@}

  ///@{
  /// Keep the volume's float RGBA of each frame (default off); see GetFloatImage.
  vtkSetMacro(CaptureFloatImage, bool);
  vtkGetMacro(CaptureFloatImage, bool);
  vtkBooleanMacro(CaptureFloatImage, bool);
  ///@}

  /**
   * The volume's premultiplied RGBA of the last frame as a float point array
   * "RGBA", one value per ray cast (the renderer's viewport at an image
   * sample distance of 1), before it is blended over the scene
   * (CaptureFloatImage on). When iso-surfaces are shown it also holds each
   * ray's first surface crossing: "SurfaceDepth" (its t, world distance from
   * the near plane; -1 where none) and "SurfaceNormal" (the unit field
   * gradient there, world coordinates).
   */
  virtual vtkImageData* GetFloatImage();

  ///@{
  /**
   * Cross the cells whose field range the transfer function makes invisible
   * (zero extinction, no iso-surface value shown inside;
   * vtkHexahedralMesh::GetCellScalarRanges) without integrating them
   * (default on). Off, every cell is integrated; the image is the same,
   * which the tests check.
   */
  vtkSetMacro(SkipInvisibleCells, bool);
  vtkGetMacro(SkipInvisibleCells, bool);
  vtkBooleanMacro(SkipInvisibleCells, bool);
  ///@}

  ///@{
  /**
   * Pixels between two rays (vtkUnstructuredGridVolumeRayCastMapper's
   * setting; 0.1 to 100, default 1). Above 1 fewer rays are cast and the
   * image is stretched over the viewport.
   */
  vtkSetClampMacro(ImageSampleDistance, float, 0.1f, 100.0f);
  vtkGetMacro(ImageSampleDistance, float);
  vtkSetClampMacro(MinimumImageSampleDistance, float, 0.1f, 100.0f);
  vtkGetMacro(MinimumImageSampleDistance, float);
  vtkSetClampMacro(MaximumImageSampleDistance, float, 0.1f, 100.0f);
  vtkGetMacro(MaximumImageSampleDistance, float);
  ///@}

  ///@{
  /**
   * Adjust ImageSampleDistance to the volume's allocated render time (the
   * render window's desired update rate) in interactive renders (default off).
   */
  vtkSetClampMacro(AutoAdjustSampleDistances, vtkTypeBool, 0, 1);
  vtkGetMacro(AutoAdjustSampleDistances, vtkTypeBool);
  vtkBooleanMacro(AutoAdjustSampleDistances, vtkTypeBool);
  ///@}

  ///@{
  /**
   * A render whose window's desired update rate is at least this is
   * interactive (vtkSmartVolumeMapper's setting, default 1 frame per second);
   * below it, a still render, drawn at MinimumImageSampleDistance.
   */
  vtkSetClampMacro(InteractiveUpdateRate, double, 1.0e-10, 1.0e10);
  vtkGetMacro(InteractiveUpdateRate, double);
  ///@}

  ///@{
  /**
   * What the last frame did: the image sample distance it used, the rays it
   * cast, their cell steps, and the cells crossed without integration
   * because their field range is invisible (C++ path); and the bytes per
   * cell its path keeps for the mesh (the OpenGL path: its buffers; the C++
   * path: the mesh's arrays, its boundary hierarchy and invisible flags).
   */
  vtkGetMacro(LastImageSampleDistance, float);
  vtkGetMacro(LastNumberOfRays, vtkIdType);
  vtkGetMacro(LastNumberOfCellSteps, vtkIdType);
  vtkGetMacro(LastNumberOfSkippedCells, vtkIdType);
  vtkGetMacro(LastRenderTime, double);
  vtkGetMacro(LastBytesPerCell, double);
  ///@}

  /// The packed mesh (statistics after a render).
  vtkHexahedralMesh* GetMesh();

  /**
   * Bring the input up to date, select its scalars the way VTK's mappers do
   * (scalar mode, array name or id: point data, or cell data, whose field is
   * constant in each cell), repack the mesh if anything changed, and return
   * it. Rendering calls this itself.
   */
  virtual vtkHexahedralMesh* UpdateMesh();

  /**
   * Copy another hexahedral mapper's options (and vtkAbstractMapper's scalar
   * selection and blend mode) and share its packed mesh, so that the two
   * render the same input without packing it twice.
   */
  void ShallowCopy(vtkAbstractMapper* mapper) override;

protected:
  vtkHexahedralVolumeMapper();
  ~vtkHexahedralVolumeMapper() override;

  /// Whether the blend mode renders the volume's emission and its iso-surfaces.
  void GetBlendParts(bool& volume, bool& surfaces);

  /// UpdateMesh's error where the point or cell array selected is not in `grid`.
  void ReportMissingArray(vtkUnstructuredGrid* grid);

  /// +1 for maximum, -1 for minimum intensity projection, 0 for the others.
  int GetProjection();

  /**
   * FieldTolerance, a fraction of the scalar range; for the adaptive ground
   * truth (`groundTruth`) at most 1e-12.
   */
  double GetFieldToleranceFraction(bool groundTruth) const;

  /**
   * GetFieldToleranceFraction in the packed mesh's scalar units.
   */
  double GetFieldToleranceInScalarUnits(bool groundTruth);

  /**
   * The start of a frame: the image sample distance it uses (level of
   * detail), with its timer started. EndFrame stops the timer and keeps
   * what the next frame's adjustment needs.
   */
  float BeginFrame(vtkRenderer* renderer, vtkVolume* volume);
  void EndFrame(vtkIdType rays, vtkIdType cellSteps, vtkIdType skippedCells);

  int NumberOfGaussPoints = 3;
  double EarlyTerminationOpacity = 0.99999;
  int MaximumStepsPerRay = 10000;
  int VectorMode = MAGNITUDE;
  int VectorComponent = 0;
  int SurfaceNormalMode = SMOOTH_NORMALS;
  int FieldModel = FITTED_FIELD;
  double FieldTolerance = 1e-6;
  bool UseDoublePrecision = false;
  bool CaptureFloatImage = false;
  bool SkipInvisibleCells = true;
  float ImageSampleDistance = 1.0f;
  float MinimumImageSampleDistance = 1.0f;
  float MaximumImageSampleDistance = 10.0f;
  vtkTypeBool AutoAdjustSampleDistances = 0;
  double InteractiveUpdateRate = 1.0;
  float LastImageSampleDistance = 1.0f;
  vtkIdType LastNumberOfRays = 0;
  vtkIdType LastNumberOfCellSteps = 0;
  vtkIdType LastNumberOfSkippedCells = 0;
  double LastRenderTime = 0.0;
  double LastBytesPerCell = 0.0;

  vtkSmartPointer<vtkHexahedralMesh> Mesh;
  vtkSmartPointer<vtkImageData> FloatImage;
  vtkSmartPointer<vtkTimerLog> FrameTimer;

private:
  vtkHexahedralVolumeMapper(const vtkHexahedralVolumeMapper&) = delete;
  void operator=(const vtkHexahedralVolumeMapper&) = delete;
};

#endif
